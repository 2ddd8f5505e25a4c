#include "speaker/work_cache.hpp"

#include <gtest/gtest.h>

#include "support/test_support.hpp"

namespace lipmotion::speaker {
namespace {

class WorkCacheTest : public testing::TempDirTest {};

TEST_F(WorkCacheTest, AnOutputIsFreshOnlyWithItsOwnKey) {
  const auto output = temp("model.json");
  const nlohmann::json key{{"pass", "dynamics"}, {"tracks", {"abc", "def"}}};
  EXPECT_FALSE(is_fresh(output, key)) << "no output yet";
  testing::write_file(output, "{}");
  EXPECT_FALSE(is_fresh(output, key)) << "an output without its key (a build killed between the two) is stale";
  record_key(output, key);
  EXPECT_TRUE(is_fresh(output, key));
  EXPECT_FALSE(is_fresh(output, nlohmann::json{{"pass", "dynamics"}, {"tracks", {"abc"}}})) << "other inputs";
  std::filesystem::remove(output);
  EXPECT_FALSE(is_fresh(output, key)) << "the key without its output";
  testing::write_file(output, "{}");
  testing::write_file(key_path_for(output), "garbage");
  EXPECT_FALSE(is_fresh(output, key));
}

}  // namespace
}  // namespace lipmotion::speaker
