lipmotion_test(survey_tests
  SOURCES analysis_test.cpp design_test.cpp pages_test.cpp pool_test.cpp request_test.cpp statistics_test.cpp store_test.cpp
  LIBS lipmotion_survey lipmotion_web PkgConfig::SQLITE)

# The server in a real process, driven over HTTP (cpp-httplib's client), over raw sockets (its
# limits) and by a headless browser.
lipmotion_test(survey_session_tests
  SOURCES session_test.cpp limits_test.cpp
  LIBS PkgConfig::HTTPLIB nlohmann_json::nlohmann_json)
target_compile_definitions(survey_session_tests PRIVATE LIPMOTION_BINARY="$<TARGET_FILE:lipmotion>")

# Two whole participants through headless Chromium driven by playwright-core (tests/browser; its
# node_modules come from `npm ci`, which the script runs offline when they are missing). Exit 77:
# no chromium or no playwright-core, reported as a skip.
find_program(NODE_PROGRAM node)
if(NODE_PROGRAM)
  add_test(NAME SurveyBrowser.TwoParticipantsInHeadlessChromium
    COMMAND ${NODE_PROGRAM} ${PROJECT_SOURCE_DIR}/tests/browser/survey.test.mjs
      --lipmotion $<TARGET_FILE:lipmotion> --source ${PROJECT_SOURCE_DIR}
      --work ${CMAKE_CURRENT_BINARY_DIR}/browser-test)
  set_tests_properties(SurveyBrowser.TwoParticipantsInHeadlessChromium PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 240)
endif()
