# The CLI: main.cpp plus one file per subcommand (commands/*.cpp register themselves).
file(GLOB LIPMOTION_COMMAND_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/commands/*.cpp)
add_executable(lipmotion main.cpp command.cpp ${LIPMOTION_COMMAND_SOURCES})
target_compile_definitions(lipmotion PRIVATE LIPMOTION_VERSION="${PROJECT_VERSION}")
target_include_directories(lipmotion PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
find_package(CLI11 REQUIRED)
# Every stage library; each command uses the ones it needs.
foreach(stage IN LISTS LIPMOTION_STAGES)
  target_link_libraries(lipmotion PRIVATE lipmotion_${stage})
endforeach()
target_link_libraries(lipmotion PRIVATE CLI11::CLI11)
set_target_properties(lipmotion PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
