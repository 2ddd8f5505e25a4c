# Tests mirror src/: tests/<stage>/ for each stage's unit tests, tests/e2e/ drives the CLI on the
# embedded GRID sample in data/.
find_package(GTest REQUIRED)
include(GoogleTest)

add_library(lipmotion_test_support STATIC support/test_support.cpp support/child_process.cpp support/loopback_socket.cpp)
target_include_directories(lipmotion_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(lipmotion_test_support PUBLIC lipmotion_core GTest::gtest)
target_compile_definitions(lipmotion_test_support PRIVATE
  LIPMOTION_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  LIPMOTION_BINARY="$<TARGET_FILE:lipmotion>")

# lipmotion_test(NAME SOURCES a.cpp b.cpp LIBS lipmotion_x ...)
function(lipmotion_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} lipmotion_test_support GTest::gtest_main GTest::gmock)
  add_dependencies(${name} lipmotion)
  gtest_discover_tests(${name} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} DISCOVERY_TIMEOUT 60)
endfunction()

# web has no folder of its own: its server is tested through its users' tests (survey, serve).
foreach(dir IN LISTS LIPMOTION_STAGES ITEMS e2e fuzz capi)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()

# The stage picture in docs/ARCHITECTURE.md is drawn from the CMake files: it must follow them.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME Docs.ArchitectureFigureFollowsTheBuild
           COMMAND Python3::Interpreter ${PROJECT_SOURCE_DIR}/docs/figures/architecture.py --check)
endif()
