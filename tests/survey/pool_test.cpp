// Reading a pool: CLIP.METHOD.mp4 folders and clip,method,file manifests, with clear errors for
// names, duplicates and malformed manifests; and the checks prepare makes before any video is
// opened (missing methods, too few methods).
#include <fstream>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.hpp"
#include "error_text.hpp"
#include "support/test_support.hpp"
#include "survey/pool.hpp"

namespace lipmotion::survey {
namespace {
namespace fs = std::filesystem;
using ::testing::HasSubstr;

class PoolTest : public lipmotion::testing::TempDirTest {
 protected:
  fs::path touch(const std::string& name) {
    const fs::path file = temp(name);
    fs::create_directories(file.parent_path());
    std::ofstream(file) << "x";
    return file;
  }
};

TEST_F(PoolTest, AFolderOfClipMethodVideos) {
  touch("pool/b.real.mp4");
  touch("pool/a.dpds.webm");
  touch("pool/a.real.mp4");
  touch("pool/notes.txt");    // not a video: ignored
  touch("pool/survey.json");  // nor this
  const std::vector<PoolVideo> pool = read_pool(temp("pool"));
  ASSERT_EQ(pool.size(), 3u);
  EXPECT_EQ(pool[0].clip, "a");
  EXPECT_EQ(pool[0].method, "dpds");
  EXPECT_EQ(pool[0].file.filename(), "a.dpds.webm");
  EXPECT_EQ(pool[1].method, "real");
  EXPECT_EQ(pool[2].clip, "b");
}

TEST_F(PoolTest, ManifestPathsAreRelativeToIt) {
  touch("videos/one.mp4");
  std::ofstream(temp("pool.csv")) << "# made by hand\nclip,method,file\nc1, real ,videos/one.mp4\nc1,dpds,"
                                  << temp("videos/one.mp4").string() << "\n";
  const std::vector<PoolVideo> pool = read_pool(temp("pool.csv"));
  ASSERT_EQ(pool.size(), 2u);
  EXPECT_EQ(pool[1].method, "real");
  EXPECT_EQ(fs::weakly_canonical(pool[1].file), fs::weakly_canonical(temp("videos/one.mp4")));
}

TEST_F(PoolTest, BadPoolsAreClearErrors) {
  touch("unnamed/video.mp4");
  EXPECT_THAT(error_text([&] { read_pool(temp("unnamed")); }), HasSubstr("CLIP.METHOD"));
  touch("badname/a.dp ds.mp4");
  EXPECT_THAT(error_text([&] { read_pool(temp("badname")); }), HasSubstr("letters, digits"));
  fs::create_directories(temp("empty"));
  EXPECT_THAT(error_text([&] { read_pool(temp("empty")); }), HasSubstr("no videos"));
  EXPECT_THAT(error_text([&] { read_pool(temp("missing")); }), HasSubstr("no such pool"));

  std::ofstream(temp("noheader.csv")) << "c1,real,x.mp4\n";
  EXPECT_THAT(error_text([&] { read_pool(temp("noheader.csv")); }), HasSubstr("header"));
  std::ofstream(temp("short.csv")) << "clip,method,file\nc1,real\n";
  EXPECT_THAT(error_text([&] { read_pool(temp("short.csv")); }), HasSubstr("short.csv:2"));
  std::ofstream(temp("twice.csv")) << "clip,method,file\nc1,real,x.mp4\nc1,real,y.mp4\n";
  EXPECT_THAT(error_text([&] { read_pool(temp("twice.csv")); }), HasSubstr("two videos of clip 'c1' by method 'real'"));
  std::ofstream(temp("blank.csv")) << "\n\n";
  EXPECT_THAT(error_text([&] { read_pool(temp("blank.csv")); }), HasSubstr("empty pool manifest"));
}

TEST_F(PoolTest, PrepareRefusesClipsWithoutEveryMethodAndSingleMethods) {
  touch("pool/a.real.mp4");
  touch("pool/a.dpds.mp4");
  touch("pool/b.real.mp4");
  PrepareOptions options;
  options.pool = temp("pool");
  options.output = temp("survey.json");
  EXPECT_THAT(error_text([&] { prepare_survey(options); }), HasSubstr("b (no dpds)"));
  options.methods = {"real", "slds"};
  EXPECT_THAT(error_text([&] { prepare_survey(options); }), HasSubstr("no 'slds' videos"));
  options.methods = {"real"};
  EXPECT_THROW(prepare_survey(options), UsageError);
  fs::remove(temp("pool/a.dpds.mp4"));
  options.methods.clear();
  EXPECT_THAT(error_text([&] { prepare_survey(options); }), HasSubstr("only one method"));
  EXPECT_FALSE(fs::exists(temp("survey.json")));
}

TEST(VideoContentType, FollowsTheExtension) {
  EXPECT_EQ(video_content_type("a.real.mp4"), "video/mp4");
  EXPECT_EQ(video_content_type("a.real.WEBM"), "video/webm");
  EXPECT_EQ(video_content_type("a.real.ogv"), "video/ogg");
}

}  // namespace
}  // namespace lipmotion::survey
