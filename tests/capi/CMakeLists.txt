# The C library: its calls and errors against the build tree's library, and the C examples built
# with pkg-config against an installed prefix.
if(NOT TARGET lipmotion_capi)
  return()
endif()
lipmotion_test(capi_tests SOURCES session_test.cpp installed_examples_test.cpp LIBS lipmotion_capi lipmotion_media)
add_dependencies(capi_tests lipmotion_capi lipmotion_documentation)
