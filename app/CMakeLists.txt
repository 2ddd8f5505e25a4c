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

# The man page and the bash completion, made from the built program itself (its --help and its
# own command and option tables: commands/completion.cpp), so that they always match it.
set(LIPMOTION_COMPLETION ${PROJECT_BINARY_DIR}/share/lipmotion.bash)
add_custom_command(OUTPUT ${LIPMOTION_COMPLETION}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${PROJECT_BINARY_DIR}/share
  COMMAND lipmotion completion bash > ${LIPMOTION_COMPLETION}
  DEPENDS lipmotion
  COMMENT "Shell completion from lipmotion's command tables")
set(LIPMOTION_OUTPUTS ${LIPMOTION_COMPLETION})
find_program(LIPMOTION_HELP2MAN help2man)
if(LIPMOTION_HELP2MAN)
  set(LIPMOTION_MAN_PAGE ${PROJECT_BINARY_DIR}/share/lipmotion.1)
  add_custom_command(OUTPUT ${LIPMOTION_MAN_PAGE}
    COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:lipmotion> -DHELP2MAN=${LIPMOTION_HELP2MAN}
            -DVERSION=${PROJECT_VERSION} -DOUTPUT=${LIPMOTION_MAN_PAGE} -P ${CMAKE_CURRENT_SOURCE_DIR}/man_page.cmake
    DEPENDS lipmotion ${CMAKE_CURRENT_SOURCE_DIR}/man_page.cmake
    COMMENT "Man page from lipmotion --help")
  list(APPEND LIPMOTION_OUTPUTS ${LIPMOTION_MAN_PAGE})
  install(FILES ${LIPMOTION_MAN_PAGE} DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
else()
  message(WARNING "help2man not found (scripts/setup installs it): no man page is built or installed")
endif()
add_custom_target(lipmotion_documentation ALL DEPENDS ${LIPMOTION_OUTPUTS})
install(FILES ${LIPMOTION_COMPLETION} DESTINATION ${CMAKE_INSTALL_DATADIR}/bash-completion/completions RENAME lipmotion)
