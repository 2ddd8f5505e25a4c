// Files that are no media at all fail the same way for the audio and the video decoder.
#include <functional>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "media/audio_decoder.hpp"
#include "media/video_decoder.hpp"
#include "media_test_files.hpp"
#include "support/test_support.hpp"

namespace lipmotion::media {
namespace {
using ::testing::HasSubstr;

struct Reader {
  std::string name;
  std::function<void(const std::filesystem::path&)> read;
};

class UnreadableFileTest : public testing::TempDirTest, public ::testing::WithParamInterface<Reader> {
 protected:
  std::string error_of(const std::filesystem::path& path) {
    return testing::error_about(path, [&] { GetParam().read(path); });
  }
};

TEST_P(UnreadableFileTest, MissingFile) { EXPECT_THAT(error_of(temp("absent.mpg")), HasSubstr("no such file")); }

TEST_P(UnreadableFileTest, EmptyFile) {
  testing::write_bytes(temp("empty.mpg"), "");
  EXPECT_THAT(error_of(temp("empty.mpg")), HasSubstr("not a media file FFmpeg can read"));
}

TEST_P(UnreadableFileTest, RandomBytes) {
  testing::write_bytes(temp("noise.mpg"), testing::random_bytes(50000, 7));
  EXPECT_THAT(error_of(temp("noise.mpg")), HasSubstr(temp("noise.mpg").string()));
}

TEST_P(UnreadableFileTest, TextWithAMediaFilesName) {
  testing::write_bytes(temp("notes.mp4"), "milk, eggs, a new phone\n");
  EXPECT_THAT(error_of(temp("notes.mp4")), HasSubstr("not a media file FFmpeg can read"));
}

TEST_P(UnreadableFileTest, Folder) {
  std::filesystem::create_directory(temp("clip.mpg"));
  EXPECT_THAT(error_of(temp("clip.mpg")), HasSubstr("is a folder"));
}

INSTANTIATE_TEST_SUITE_P(
    Decoders, UnreadableFileTest,
    ::testing::Values(Reader{"audio", [](const std::filesystem::path& path) { decode_audio(path); }},
                      Reader{"video", [](const std::filesystem::path& path) { read_video_frames(path); }}),
    [](const ::testing::TestParamInfo<Reader>& info) { return info.param.name; });

}  // namespace
}  // namespace lipmotion::media
