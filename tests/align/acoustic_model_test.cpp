// The model file: a round trip keeps every number, and damaged or foreign files are refused
// with a clear error.
#include <cstdint>
#include <fstream>

#include <gtest/gtest.h>

#include "align/acoustic_model.hpp"
#include "core/error.hpp"
#include "core/text.hpp"
#include "support/test_support.hpp"

namespace lipmotion::align {
namespace {

AcousticModel small_model() {
  AcousticModel model =
      AcousticModel::prototype(Eigen::Vector3d(1, 2, 3), Eigen::Vector3d(0.5, 1, 2), Eigen::Vector3d::Constant(0.005));
  model.feature_config = "TARGETKIND = MFCC_0\n";
  model.states[4].weights = Eigen::Vector2d(0.25, 0.75);
  model.states[4].means = RowMatrix::Constant(2, 3, 0.5);
  model.states[4].variances = RowMatrix::Constant(2, 3, 0.125);
  model.phone_bigram(3, 5) = -std::numeric_limits<double>::infinity();
  model.scores = {-60.5, 3.25, -70.0, -50.0, 12};
  model.mismatches = {0.25, 0.125, 0.0, 0.5, 12};
  model.local_mismatches = {0.75, 0.375, 0.125, 1.5, 12};
  model.wrong_local_mismatches = {9.5, 2.25, 4.0, 20.0, 9};
  model.pronunciations["white"] = {{35, 5, 30}, {15, 35, 5, 30}};
  return model;
}

// small_model() with a word HMM for W AY T, 2 states per phone, its states copies of state 4.
AcousticModel model_with_word_hmm() {
  AcousticModel model = small_model();
  WordHmm word{{35, 5, 30}, 2, {}};
  word.hmm.transitions = Eigen::MatrixXd::Zero(8, 8);
  word.hmm.transitions(0, 1) = 1.0;
  for (int s = 1; s <= 6; ++s) {
    word.hmm.states.push_back(static_cast<int>(model.states.size()));
    model.states.push_back(model.states[4]);
    word.hmm.transitions(s, s) = 0.5 + 0.0625 * s;
    word.hmm.transitions(s, s + 1) = 0.5 - 0.0625 * s;
  }
  model.word_hmms.push_back(word);
  return model;
}

std::uint64_t fnv1a(const std::string& bytes) {
  std::uint64_t hash = 1469598103934665603ULL;
  for (unsigned char c : bytes) {
    hash ^= c;
    hash *= 1099511628211ULL;
  }
  return hash;
}

class AcousticModelFile : public testing::TempDirTest {};

TEST_F(AcousticModelFile, RoundTripKeepsEveryValue) {
  const AcousticModel model = small_model();
  model.save(temp("m.aligner"));
  const AcousticModel back = AcousticModel::load(temp("m.aligner"));
  EXPECT_EQ(back.feature_config, model.feature_config);
  ASSERT_EQ(back.states.size(), model.states.size());
  for (std::size_t s = 0; s < model.states.size(); ++s) {
    EXPECT_EQ(back.states[s].weights, model.states[s].weights);
    EXPECT_EQ(back.states[s].means, model.states[s].means);
    EXPECT_EQ(back.states[s].variances, model.states[s].variances);
  }
  for (int h = 0; h < kHmmCount; ++h) {
    EXPECT_EQ(back.hmms[h].states, model.hmms[h].states);
    EXPECT_EQ(back.hmms[h].transitions, model.hmms[h].transitions);
  }
  EXPECT_EQ(back.hmms[kShortPauseHmm].states[0], back.hmms[phonetics::kSilence].states[1]);
  EXPECT_EQ(back.phone_bigram, model.phone_bigram);
  EXPECT_EQ(back.scores.count, 12u);
  EXPECT_EQ(back.scores.stddev, 3.25);
  EXPECT_EQ(back.mismatches.maximum, 0.5);
  EXPECT_EQ(back.local_mismatches.mean, 0.75);
  EXPECT_EQ(back.local_mismatches.minimum, 0.125);
  EXPECT_EQ(back.local_mismatches.count, 12u);
  EXPECT_EQ(back.wrong_local_mismatches.mean, 9.5);
  EXPECT_EQ(back.wrong_local_mismatches.stddev, 2.25);
  EXPECT_EQ(back.wrong_local_mismatches.minimum, 4.0);
  EXPECT_EQ(back.wrong_local_mismatches.maximum, 20.0);
  EXPECT_EQ(back.wrong_local_mismatches.count, 9u);
  EXPECT_EQ(back.pronunciations, model.pronunciations);
}

TEST_F(AcousticModelFile, RoundTripKeepsWordHmms) {
  const AcousticModel model = model_with_word_hmm();
  model.save(temp("w.aligner"));
  const AcousticModel back = AcousticModel::load(temp("w.aligner"));
  ASSERT_EQ(back.word_hmms.size(), 1u);
  EXPECT_EQ(back.word_hmms[0].pronunciation, model.word_hmms[0].pronunciation);
  EXPECT_EQ(back.word_hmms[0].states_per_phone, 2);
  EXPECT_EQ(back.word_hmms[0].hmm.states, model.word_hmms[0].hmm.states);
  EXPECT_EQ(back.word_hmms[0].hmm.transitions, model.word_hmms[0].hmm.transitions);
  EXPECT_EQ(back.states.size(), model.states.size());
  EXPECT_EQ(back.hmm_count(), kHmmCount + 1);
  EXPECT_EQ(back.find_word_hmm(std::vector<phonetics::PhoneId>{35, 5, 30}), kHmmCount);
  EXPECT_EQ(back.word_hmms[0].phone_of_state(3), 5);
}

// The file of `model` as an older version wrote it: without the sections that came later, which
// for a model without word HMMs and corrections are their (zero) counts, 4 bytes each, and the
// posterior boundary scale (a double, version 4), the local mismatch statistics (five 8-byte
// values, version 5), the word pair corrections' (zero) count (version 6) and the wrong
// transcripts' local mismatch statistics (version 7).
std::string as_older_version(const std::string& current, int version) {
  std::string bytes = current;
  const std::size_t later_counts = version == 1 ? 2 : version == 2 ? 1 : 0;
  const std::size_t scale = version < 4 ? 8 : 0;
  const std::size_t statistics = version < 5 ? 40 : 0;
  const std::size_t word_pairs = version < 6 ? 4 : 0;
  // checksum, wrong transcripts' statistics, word pair count, statistics, scale, zero counts
  bytes.erase(bytes.size() - 8 - 40 - word_pairs - statistics - scale - 4 * later_counts);
  bytes[18] = static_cast<char>(version);
  const std::uint64_t sum = fnv1a(bytes);
  bytes.append(reinterpret_cast<const char*>(&sum), sizeof sum);
  return bytes;
}

TEST_F(AcousticModelFile, ReadsVersionOneToSixFiles) {
  AcousticModel model = small_model();
  model.posterior_boundary_scale = 0.05;
  model.local_mismatches.count = 7;
  model.save(temp("m.aligner"));
  for (int version : {1, 2, 3, 4, 5, 6}) {
    const auto path = temp("v" + std::to_string(version) + ".aligner");
    std::ofstream(path, std::ios::binary) << as_older_version(read_file(temp("m.aligner")), version);
    const AcousticModel back = AcousticModel::load(path);
    EXPECT_TRUE(back.word_hmms.empty());
    EXPECT_TRUE(back.boundary_corrections.empty());
    // Viterbi boundaries before version 4, as those versions had; no local mismatch check before 5.
    EXPECT_EQ(back.posterior_boundary_scale, version >= 4 ? 0.05 : 0.0);
    EXPECT_EQ(back.local_mismatches.count, version >= 5 ? 7u : 0u);
    // No wrong transcripts' figures before 7 (small_model() has them): the right ones' check alone.
    EXPECT_EQ(back.wrong_local_mismatches.count, version >= 7 ? 9u : 0u);
    EXPECT_EQ(back.states.size(), model.states.size());
    EXPECT_EQ(back.pronunciations, model.pronunciations);
  }
}

TEST_F(AcousticModelFile, BoundaryCorrectionsRoundTrip) {
  AcousticModel model = small_model();
  model.boundary_corrections.set({phonetics::parse_phone("N"), phonetics::parse_phone("B")}, {0.02, 17});
  model.boundary_corrections.set({phonetics::kSilence, phonetics::parse_phone("S")}, {-0.03, 4});
  model.save(temp("m.aligner"));
  const AcousticModel back = AcousticModel::load(temp("m.aligner"));
  ASSERT_EQ(back.boundary_corrections.shifts().size(), 2u);
  EXPECT_EQ(back.boundary_corrections.shifts().at({phonetics::parse_phone("N"), phonetics::parse_phone("B")}).seconds,
            0.02);
  EXPECT_EQ(back.boundary_corrections.shifts().at({phonetics::parse_phone("N"), phonetics::parse_phone("B")}).count,
            17u);
  EXPECT_EQ(back.boundary_corrections.shifts().at({phonetics::kSilence, phonetics::parse_phone("S")}).seconds, -0.03);
  EXPECT_TRUE(back.boundary_corrections.word_pair_shifts().empty());
}

TEST_F(AcousticModelFile, WordPairCorrectionsRoundTrip) {
  AcousticModel model = small_model();
  model.boundary_corrections.set(WordPair{"seven", "soon"}, {0.04, 14});
  model.boundary_corrections.set(WordPair{"", "place"}, {0.1, 34});
  model.save(temp("m.aligner"));
  const AcousticModel back = AcousticModel::load(temp("m.aligner"));
  ASSERT_EQ(back.boundary_corrections.word_pair_shifts().size(), 2u);
  EXPECT_EQ(back.boundary_corrections.word_pair_shifts().at({"seven", "soon"}).seconds, 0.04);
  EXPECT_EQ(back.boundary_corrections.word_pair_shifts().at({"seven", "soon"}).count, 14u);
  EXPECT_EQ(back.boundary_corrections.word_pair_shifts().at({"", "place"}).seconds, 0.1);
  EXPECT_TRUE(back.boundary_corrections.shifts().empty());
  model.boundary_corrections.set(WordPair{"seven", "soon"}, {2.0, 14});  // an absurd shift in the file
  model.save(temp("absurd.aligner"));
  try {
    AcousticModel::load(temp("absurd.aligner"));
    ADD_FAILURE() << "loaded";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("bad word pair boundary correction"), std::string::npos);
  }
}

TEST_F(AcousticModelFile, PosteriorBoundaryScaleRoundTripsAndIsValidated) {
  AcousticModel model = small_model();
  model.posterior_boundary_scale = 0.05;
  model.save(temp("m.aligner"));
  EXPECT_EQ(AcousticModel::load(temp("m.aligner")).posterior_boundary_scale, 0.05);
  model.posterior_boundary_scale = -0.1;
  EXPECT_THROW(model.validate(), Error);
  model.posterior_boundary_scale = 2.0;
  EXPECT_THROW(model.validate(), Error);
}

TEST_F(AcousticModelFile, RejectsForeignTruncatedAndCorruptFiles) {
  small_model().save(temp("m.aligner"));
  const std::string bytes = read_file(temp("m.aligner"));
  const auto write = [&](const std::string& name, const std::string& content) {
    std::ofstream(temp(name), std::ios::binary) << content;
    return temp(name);
  };
  const auto message_of = [](const std::filesystem::path& p) {
    try {
      AcousticModel::load(p);
    } catch (const Error& e) {
      EXPECT_EQ(e.file(), p);
      return std::string(e.what());
    }
    return std::string("loaded");
  };
  EXPECT_NE(message_of(write("foreign", "{\"json\": true}")).find("not a lipmotion aligner model"), std::string::npos);
  EXPECT_NE(message_of(write("empty", "")).find("not a lipmotion aligner model"), std::string::npos);
  EXPECT_NE(message_of(write("short", bytes.substr(0, bytes.size() / 2))).find("truncated"), std::string::npos);
  std::string flipped = bytes;
  flipped[bytes.size() / 2] ^= 0x10;
  EXPECT_NE(message_of(write("flipped", flipped)).find("corrupt"), std::string::npos);
  std::string future = bytes;
  future[18] = 9;  // the version field, right after the magic
  EXPECT_NE(message_of(write("future", future)).find("version 9"), std::string::npos);
  EXPECT_NE(message_of(temp("missing")).find("loaded"), 0u);
}

TEST(AcousticModel, ValidateRejectsBadParameters) {
  AcousticModel model = small_model();
  model.validate();
  model.states[2].variances(0, 1) = 0.0;
  EXPECT_THROW(model.validate(), Error);
  model = small_model();
  model.states[2].weights[0] = 0.5;
  EXPECT_THROW(model.validate(), Error);
  model = small_model();
  model.hmms[7].transitions(1, 1) = 0.9;
  EXPECT_THROW(model.validate(), Error);
  model = small_model();
  model.states[1].means(0, 0) = std::nan("");
  EXPECT_THROW(model.validate(), Error);
  model = small_model();
  model.pronunciations["white"][1].push_back(phonetics::kNoPhone);
  EXPECT_THROW(model.validate(), Error);
  model = model_with_word_hmm();
  model.validate();
  model.word_hmms[0].states_per_phone = 3;  // 6 states are not 3 per phone of W AY T
  EXPECT_THROW(model.validate(), Error);
  model = model_with_word_hmm();
  model.word_hmms[0].hmm.states[2] = static_cast<int>(model.states.size());
  EXPECT_THROW(model.validate(), Error);
  model = model_with_word_hmm();
  model.word_hmms.push_back(model.word_hmms[0]);  // two alike
  EXPECT_THROW(model.validate(), Error);
  model = model_with_word_hmm();
  model.word_hmms[0].hmm.transitions(3, 3) = 0.1;
  EXPECT_THROW(model.validate(), Error);
}

}  // namespace
}  // namespace lipmotion::align
