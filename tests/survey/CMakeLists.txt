lipmotion_test(survey_tests
  SOURCES analysis_test.cpp design_test.cpp pages_test.cpp pool_test.cpp statistics_test.cpp store_test.cpp
  LIBS lipmotion_survey PkgConfig::SQLITE)

# The server in a real process, driven over HTTP (cpp-httplib's client) and by a headless browser.
lipmotion_test(survey_session_tests
  SOURCES session_test.cpp child_process.cpp
  LIBS PkgConfig::HTTPLIB nlohmann_json::nlohmann_json)
target_compile_definitions(survey_session_tests PRIVATE LIPMOTION_BINARY="$<TARGET_FILE:lipmotion>")
