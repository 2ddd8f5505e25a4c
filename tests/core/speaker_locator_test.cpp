#include "core/speaker_locator.hpp"

#include <cstdlib>

#include <gtest/gtest.h>

#include "core/error.hpp"
#include "support/test_support.hpp"

namespace lipmotion {
namespace {
namespace fs = std::filesystem;

class SpeakerLocatorTest : public testing::TempDirTest {
 protected:
  void SetUp() override {
    TempDirTest::SetUp();
    unsetenv(kSpeakerEnvironmentVariable.data());
  }
  fs::path speaker_with(const std::string& name, const std::vector<std::string>& files) {
    const fs::path dir = temp(name);
    fs::create_directories(dir);
    for (const std::string& file : files) testing::write_file(dir / file, "x");
    return dir;
  }
};

TEST_F(SpeakerLocatorTest, ConventionalNamesWithoutAManifest) {
  const fs::path dir = speaker_with("s", {"aligner.hmm", "face.aam", "dpds.json", "slds.json"});
  EXPECT_EQ(find_speaker(dir), dir);
  EXPECT_EQ(speaker_model_file(dir, SpeakerModel::aligner), dir / "aligner.hmm");
  EXPECT_EQ(speaker_model_file(dir, SpeakerModel::face), dir / "face.aam");
  EXPECT_EQ(speaker_model_file(dir, SpeakerModel::dynamics), dir / "dpds.json");
  EXPECT_EQ(resolve_model("slds", dir, SpeakerModel::dynamics), dir / "slds.json");
  EXPECT_EQ(resolve_model("other/model.json", dir, SpeakerModel::dynamics), fs::path("other/model.json"));
  EXPECT_EQ(resolve_model("my.hmm", dir, SpeakerModel::aligner), fs::path("my.hmm"));
}

TEST_F(SpeakerLocatorTest, TheManifestNamesTheFilesAndTheDefaultDynamics) {
  const fs::path dir = speaker_with("s", {"a.hmm", "f.aam", "d1.json", "s1.json"});
  testing::write_file(dir / "speaker.json", R"({"models": {"aligner": "a.hmm", "face": "f.aam",
      "dynamics": {"dpds": "d1.json", "slds": "s1.json"}, "default_dynamics": "slds"}})");
  EXPECT_EQ(resolve_model({}, dir, SpeakerModel::aligner), dir / "a.hmm");
  EXPECT_EQ(resolve_model({}, dir, SpeakerModel::face), dir / "f.aam");
  EXPECT_EQ(resolve_model({}, dir, SpeakerModel::dynamics), dir / "s1.json");
  EXPECT_EQ(resolve_model("dpds", dir, SpeakerModel::dynamics), dir / "d1.json");
}

TEST_F(SpeakerLocatorTest, TheAdaptationPriorIsTheFreeAlignerElseTheAligner) {
  const fs::path with_free = speaker_with("free", {"aligner.hmm", "aligner_free.hmm", "face.aam", "dpds.json"});
  EXPECT_EQ(speaker_model_file(with_free, SpeakerModel::adaptation_prior), with_free / "aligner_free.hmm");
  const fs::path without = speaker_with("plain", {"aligner.hmm", "face.aam", "dpds.json"});
  EXPECT_EQ(speaker_model_file(without, SpeakerModel::adaptation_prior), without / "aligner.hmm");
  const fs::path named = speaker_with("named", {"a.hmm", "prior.hmm", "face.aam", "dpds.json"});
  testing::write_file(named / "speaker.json", R"({"models": {"aligner": "a.hmm", "adaptation_prior": "prior.hmm"}})");
  EXPECT_EQ(speaker_model_file(named, SpeakerModel::adaptation_prior), named / "prior.hmm");
}

void expect_error(const std::function<void()>& call, const std::string& part) {
  try {
    call();
    ADD_FAILURE() << "no error (expected: " << part << ")";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
    EXPECT_FALSE(e.file().empty()) << e.what();
  }
}

TEST_F(SpeakerLocatorTest, MissingModelsBadManifestsAndFoldersThatAreNoSpeaker) {
  const fs::path dir = speaker_with("s", {"aligner.hmm"});
  expect_error([&] { speaker_model_file(dir, SpeakerModel::face); }, "has no face model");
  expect_error([&] { resolve_model("hmm", dir, SpeakerModel::dynamics); }, "has no dynamics model (hmm.json");
  expect_error([&] { find_speaker(temp("nothing")); }, "not a speaker folder");
  const fs::path bad = speaker_with("bad", {"face.aam"});
  testing::write_file(bad / "speaker.json", "{not json");
  expect_error([&] { speaker_model_file(bad, SpeakerModel::face); }, "invalid JSON");
  testing::write_file(bad / "speaker.json", R"({"models": {"face": "../../etc/passwd"}})");
  expect_error([&] { speaker_model_file(bad, SpeakerModel::face); }, "not a file name inside the speaker folder");
  testing::write_file(bad / "speaker.json", R"({"models": {"face": 3}})");
  expect_error([&] { speaker_model_file(bad, SpeakerModel::face); }, "is not a file name");
}

TEST_F(SpeakerLocatorTest, TheEnvironmentVariableComesAfterTheOptionAndBeforeTheDefaults) {
  const fs::path a = speaker_with("a", {"face.aam"}), b = speaker_with("b", {"face.aam"});
  setenv(kSpeakerEnvironmentVariable.data(), b.c_str(), 1);
  EXPECT_EQ(find_speaker(a), a);
  EXPECT_EQ(find_speaker({}), b);
  EXPECT_EQ(resolve_model({}, {}, SpeakerModel::face), b / "face.aam");
  setenv(kSpeakerEnvironmentVariable.data(), temp("none").c_str(), 1);
  expect_error([] { find_speaker({}); }, "LIPMOTION_SPEAKER names no speaker folder");
  unsetenv(kSpeakerEnvironmentVariable.data());
  // Without either: the installed default speaker or the source tree's, in that order.
  const std::vector<fs::path> places = default_speaker_candidates();
  ASSERT_EQ(places.size(), 2u);
  EXPECT_EQ(places[0].filename(), "default");
  EXPECT_EQ(places[0].parent_path().parent_path().parent_path().filename(), "share");
  EXPECT_EQ(find_speaker({}), testing::source_dir() / "models" / "grid_s1");
}

}  // namespace
}  // namespace lipmotion
