lipmotion_test(serve_tests
  SOURCES websocket_test.cpp face_pack_test.cpp visitor_test.cpp
  LIBS lipmotion_serve lipmotion_face)

# The server in a real process, driven over raw sockets: the handshake and its refusals, broken
# and oversized frames, the limits, many connections opened and dropped.
lipmotion_test(serve_server_tests
  SOURCES server_test.cpp
  LIBS lipmotion_serve nlohmann_json::nlohmann_json)

# A visitor in headless Chromium (tests/browser/serve.test.mjs): typed text, then the fake
# microphone playing a GRID clip. Exit 77: no chromium or no playwright-core, reported as a skip.
find_program(NODE_PROGRAM node)
if(NODE_PROGRAM)
  add_test(NAME ServeBrowser.TypedTextAndMicrophoneInHeadlessChromium
    COMMAND ${NODE_PROGRAM} ${PROJECT_SOURCE_DIR}/tests/browser/serve.test.mjs
      --lipmotion $<TARGET_FILE:lipmotion> --source ${PROJECT_SOURCE_DIR}
      --work ${CMAKE_CURRENT_BINARY_DIR}/browser-test --listen-seconds 6)
  set_tests_properties(ServeBrowser.TypedTextAndMicrophoneInHeadlessChromium PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 180)
  # The page's microphone worklet in Node against its definition (no browser needed).
  add_test(NAME ServeWorklet.SamplesKeepToTheAudioClock
    COMMAND ${NODE_PROGRAM} ${CMAKE_CURRENT_SOURCE_DIR}/worklet_test.mjs ${PROJECT_SOURCE_DIR}/src/serve/assets/worklet.js)
endif()
