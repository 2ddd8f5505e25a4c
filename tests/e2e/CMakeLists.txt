# End-to-end tests: each <topic>_test.cpp here is one test program that drives the built
# lipmotion CLI on the embedded GRID sample (no library calls beyond the test support).
file(GLOB LIPMOTION_E2E_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
foreach(source IN LISTS LIPMOTION_E2E_SOURCES)
  get_filename_component(topic ${source} NAME_WE)
  string(REGEX REPLACE "_test$" "" topic ${topic})
  lipmotion_test(e2e_${topic}_tests SOURCES ${source} LIBS lipmotion_core)
endforeach()
