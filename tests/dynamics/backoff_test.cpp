// Phones the speaker never said: the articulatory parents, the HH and diphthong rewrites
// (batch and stream alike), and every model's frames staying in the range of the real faces
// whatever phone a sentence starts with.
#include "dynamics/backoff.hpp"

#include <algorithm>
#include <filesystem>

#include <gtest/gtest.h>

#include "core/error.hpp"
#include "dynamics/model.hpp"
#include "dynamics/motion_filter.hpp"
#include "support/test_support.hpp"
#include "synthetic.hpp"
#include "track/track_io.hpp"

namespace lipmotion::dynamics {
namespace {

phonetics::PhoneId id(const char* name) { return phonetics::parse_phone(name); }

std::vector<phonetics::PhoneId> phones_of(std::initializer_list<std::pair<const char*, int>> runs) {
  std::vector<phonetics::PhoneId> phones;
  for (const auto& [name, frames] : runs) phones.insert(phones.end(), static_cast<std::size_t>(frames), id(name));
  return phones;
}

// Frame counts as in GRID s1: every phone but ER HH NG OY SH UH ZH and breath, UH seen twice.
std::array<std::size_t, phonetics::kPhoneCount> grid_like_counts() {
  std::array<std::size_t, phonetics::kPhoneCount> counts{};
  counts.fill(100);
  for (const char* missing : {"ER", "HH", "NG", "OY", "SH", "ZH", "BR"}) counts[id(missing)] = 0;
  counts[id("UH")] = 2;
  return counts;
}

TEST(Backoff, MissingPhonesTakeTheirArticulatoryNeighbours) {
  const Parents parents = choose_parents(grid_like_counts(), 10);
  EXPECT_EQ(phonetics::phone_name(parents[id("SH")]), "CH");
  EXPECT_EQ(phonetics::phone_name(parents[id("ZH")]), "JH");
  EXPECT_EQ(phonetics::phone_name(parents[id("NG")]), "G");
  EXPECT_EQ(phonetics::phone_name(parents[id("ER")]), "R");
  EXPECT_EQ(phonetics::phone_name(parents[id("UH")]), "UW");
  EXPECT_EQ(phonetics::phone_name(parents[id("BR")]), "SIL");
  EXPECT_EQ(parents[id("AA")], id("AA"));
  EXPECT_EQ(describe_backoff(parents, id("OY")), "OW then IY");
  EXPECT_EQ(describe_backoff(parents, id("HH")), "the vowel after it (else AH)");
  EXPECT_EQ(describe_backoff(parents, id("ER")), "R");
  std::array<std::size_t, phonetics::kPhoneCount> nothing{};
  EXPECT_THROW(choose_parents(nothing, 10), Error);
}

TEST(Backoff, HhTakesTheMouthOfTheVowelAfterIt) {
  const Parents parents = choose_parents(grid_like_counts(), 10);
  // "hello": HH EH L OW.
  EXPECT_EQ(rewrite_phones(phones_of({{"SIL", 2}, {"HH", 2}, {"EH", 3}, {"L", 2}}), parents, 3),
            phones_of({{"SIL", 2}, {"EH", 5}, {"L", 2}}));
  // Before a consonant, or a vowel beyond the lookahead: its parent.
  EXPECT_EQ(rewrite_phones(phones_of({{"HH", 2}, {"T", 1}}), parents, 3), phones_of({{"AH", 2}, {"T", 1}}));
  EXPECT_EQ(rewrite_phones(phones_of({{"HH", 5}, {"IY", 1}}), parents, 3), phones_of({{"AH", 2}, {"IY", 4}}));
  // At the end of the sequence.
  EXPECT_EQ(rewrite_phones(phones_of({{"IY", 1}, {"HH", 2}}), parents, 3), phones_of({{"IY", 1}, {"AH", 2}}));
  // Before an unfitted diphthong: the diphthong's first part.
  EXPECT_EQ(rewrite_phones(phones_of({{"HH", 1}, {"OY", 2}}), parents, 3), phones_of({{"OW", 2}, {"IY", 1}}));
}

TEST(Backoff, UnfittedDiphthongsSplitIntoTheirParts) {
  const Parents parents = choose_parents(grid_like_counts(), 10);
  // "boy": B OY, the first half OW, the second IY.
  EXPECT_EQ(rewrite_phones(phones_of({{"B", 2}, {"OY", 6}, {"SIL", 1}}), parents, 3),
            phones_of({{"B", 2}, {"OW", 3}, {"IY", 3}, {"SIL", 1}}));
  EXPECT_EQ(rewrite_phones(phones_of({{"OY", 5}}), parents, 3), phones_of({{"OW", 3}, {"IY", 2}}));
  EXPECT_EQ(rewrite_phones(phones_of({{"OY", 1}}), parents, 3), phones_of({{"OW", 1}}));
  // The first part lasts at most the lookahead.
  EXPECT_EQ(rewrite_phones(phones_of({{"OY", 10}}), parents, 3), phones_of({{"OW", 3}, {"IY", 7}}));
  // Two runs in a row restart the split.
  EXPECT_EQ(rewrite_phones(phones_of({{"OY", 2}, {"T", 1}, {"OY", 2}}), parents, 3),
            phones_of({{"OW", 1}, {"IY", 1}, {"T", 1}, {"OW", 1}, {"IY", 1}}));
  // Fitted diphthongs stay.
  EXPECT_EQ(rewrite_phones(phones_of({{"AY", 4}}), parents, 3), phones_of({{"AY", 4}}));
}

TEST(Backoff, RewriterIsCausalWithItsLatency) {
  const Parents parents = choose_parents(grid_like_counts(), 10);
  BackoffRewriter rewriter(parents, 3);
  EXPECT_EQ(rewriter.latency(), 3u);
  const std::vector<phonetics::PhoneId> phones = phones_of({{"HH", 2}, {"OY", 4}, {"S", 3}});
  // Frames wait only for what their rewrite looks at: HH until its vowel shows, a diphthong's
  // frame i of its run until frame 2i, other phones not at all.
  const std::vector<std::size_t> expected = {0, 0, 3, 3, 4, 4, 7, 8, 9};
  std::vector<phonetics::PhoneId> out;
  for (std::size_t t = 0; t < phones.size(); ++t) {
    rewriter.push(phones[t]);
    while (const auto phone = rewriter.pop()) out.push_back(*phone);
    EXPECT_EQ(out.size(), expected[t]) << t;
  }
  EXPECT_EQ(out, rewrite_phones(phones, parents, 3));
  // The longest wait: HH runs of the lookahead.
  BackoffRewriter waiting(parents, 3);
  for (int t = 0; t < 3; ++t) {
    waiting.push(id("HH"));
    EXPECT_FALSE(waiting.pop().has_value());
  }
  waiting.push(id("HH"));
  EXPECT_TRUE(waiting.pop().has_value());
  EXPECT_THROW(
      {
        for (int t = 0; t < 5; ++t) rewriter.push(id("S"));
      },
      Error);
  Parents all{};
  for (std::size_t p = 0; p < phonetics::kPhoneCount; ++p) all[p] = static_cast<phonetics::PhoneId>(p);
  EXPECT_EQ(BackoffRewriter(all, 3).latency(), 0u);
  EXPECT_EQ(backoff_lookahead(FrameRate{25, 1}), 3u);
  EXPECT_EQ(backoff_lookahead(FrameRate{1, 1}), 1u);
}

// Models fitted on the embedded GRID sample's real tracks (32 AAM parameters).
class ModelsOnTheEmbeddedSample : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    std::vector<std::filesystem::path> files;
    for (const auto& entry : std::filesystem::directory_iterator(lipmotion::testing::sample_dir() / "tracks"))
      if (entry.path().string().ends_with(".track.csv")) files.push_back(entry.path());
    std::sort(files.begin(), files.end());
    tracks_ = track::read_tracks(files);
  }
  static void TearDownTestSuite() { tracks_.clear(); }

  static std::vector<track::Track> tracks_;
};
std::vector<track::Track> ModelsOnTheEmbeddedSample::tracks_;

TEST_F(ModelsOnTheEmbeddedSample, NoFrameLeavesTheRealFacesRangeWhateverTheFirstPhone) {
  ASSERT_FALSE(tracks_.empty());
  const Eigen::Index d = tracks_.front().dim();
  Eigen::RowVectorXd low = Eigen::RowVectorXd::Constant(d, 1e300), high = -low;
  for (const track::Track& track : tracks_) {
    low = low.cwiseMin(track.features.colwise().minCoeff());
    high = high.cwiseMax(track.features.colwise().maxCoeff());
  }
  const Eigen::RowVectorXd margin = 0.1 * (high - low);
  // "The quick brown fox jumps over the lazy dog" after the first phone, then silence.
  const std::vector<phonetics::PhoneId> sentence =
      phones_of({{"DH", 2}, {"AH", 2}, {"K", 2}, {"W", 2},  {"IH", 3}, {"K", 2},  {"B", 2},  {"R", 2},
                 {"AW", 4}, {"N", 2},  {"F", 3}, {"AA", 4}, {"K", 2},  {"S", 3},  {"JH", 2}, {"AH", 2},
                 {"M", 2},  {"P", 1},  {"S", 3}, {"OW", 3}, {"V", 2},  {"ER", 3}, {"DH", 2}, {"AH", 2},
                 {"L", 2},  {"EY", 4}, {"Z", 2}, {"IY", 3}, {"D", 2},  {"AO", 4}, {"G", 3},  {"SIL", 5}});
  for (const ModelKind kind : {ModelKind::dpds, ModelKind::slds, ModelKind::brand, ModelKind::hmm, ModelKind::arhmm}) {
    auto model = make_model(kind);
    FitOptions options;
    options.max_iterations = 30;
    model->fit(tracks_, options);
    for (std::size_t first = 0; first < phonetics::kPhoneCount; ++first) {
      std::vector<phonetics::PhoneId> phones(4, static_cast<phonetics::PhoneId>(first));
      phones.insert(phones.end(), sentence.begin(), sentence.end());
      const FeatureMatrix frames = model->most_likely(phones);
      for (Eigen::Index t = 0; t < frames.rows(); ++t)
        for (Eigen::Index k = 0; k < d; ++k)
          ASSERT_TRUE(frames(t, k) >= low[k] - margin[k] && frames(t, k) <= high[k] + margin[k])
              << kind_name(kind) << " starting with " << phonetics::phone_name(static_cast<phonetics::PhoneId>(first))
              << ": frame " << t << " y" << k << " = " << frames(t, k) << " outside [" << low[k] << ", " << high[k]
              << "] by more than 10%";
    }
  }
}

TEST_F(ModelsOnTheEmbeddedSample, StreamsGiveTheBatchFramesWithTheRewritesLatency) {
  const std::vector<phonetics::PhoneId> phones =
      phones_of({{"SIL", 3}, {"HH", 2}, {"OY", 6}, {"SH", 3}, {"UH", 3}, {"SIL", 3}});
  for (const ModelKind kind : {ModelKind::dpds, ModelKind::slds, ModelKind::hmm, ModelKind::arhmm}) {
    auto model = make_model(kind);
    FitOptions options;
    options.max_iterations = 5;
    options.min_phone_frames = 40;  // so that HH and the diphthongs are not fitted
    model->fit(tracks_, options);
    ASSERT_NE(model->parents()[id("OY")], id("OY"));
    const FeatureMatrix whole = model->most_likely(phones);
    auto stream = model->stream();
    const std::size_t filter_latency =
        model->motion_filter() ? static_cast<std::size_t>(model->motion_filter()->future()) : 0;
    const std::size_t latency = backoff_lookahead(model->fps()) + filter_latency;
    EXPECT_EQ(stream->latency(), latency) << kind_name(kind);
    FeatureMatrix streamed(whole.rows(), whole.cols());
    Eigen::Index popped = 0;
    for (std::size_t t = 0; t < phones.size(); ++t) {
      stream->push(phones[t]);
      while (popped < streamed.rows() && stream->pop(streamed.row(popped).data())) ++popped;
      EXPECT_GE(static_cast<std::size_t>(popped) + latency, t + 1) << kind_name(kind);
    }
    stream->finish();
    while (popped < streamed.rows() && stream->pop(streamed.row(popped).data())) ++popped;
    ASSERT_EQ(popped, whole.rows());
    EXPECT_LT((streamed - whole).cwiseAbs().maxCoeff(), 1e-9) << kind_name(kind);
    // Phones that are not rewritten come out on their own push (the plain path: no motion filter latency).
    auto plain = model->stream(Generation::plain);
    for (const phonetics::PhoneId phone : phones_of({{"SIL", 2}, {"AA", 3}, {"S", 2}})) {
      plain->push(phone);
      EXPECT_TRUE(plain->pop(streamed.row(0).data())) << kind_name(kind);
    }
  }
}

}  // namespace
}  // namespace lipmotion::dynamics
