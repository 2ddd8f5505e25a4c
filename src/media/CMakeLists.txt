# FFmpeg (libav*) is used only in this stage: decoding here, encoding beside it.
pkg_check_modules(FFMPEG REQUIRED IMPORTED_TARGET libavformat libavcodec libavutil libswresample libswscale)

add_library(lipmotion_media STATIC
  audio_decoder.cpp
  checksum.cpp
  ffmpeg_input.cpp
  stream_resampler.cpp
  video_decoder.cpp
  video_writer.cpp)
target_link_libraries(lipmotion_media PUBLIC lipmotion_core PRIVATE PkgConfig::FFMPEG)
