// SLDS, AR-HMM and HMM against known models; model files; streams; bad input.
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "core/error.hpp"
#include "dynamics/arhmm.hpp"
#include "dynamics/dpds.hpp"
#include "dynamics/hmm.hpp"
#include "dynamics/slds.hpp"
#include "support/test_support.hpp"
#include "synthetic.hpp"

namespace lipmotion::dynamics {
namespace {

using testing::TrueLinearModel;

TEST(Slds, LikelihoodNeverDropsOverEmIterations) {
  for (const bool per_phone : {true, false}) {
    std::mt19937_64 rng(11);
    TrueLinearModel truth = TrueLinearModel::random(rng, 4, 0.3, 0.2);
    const std::vector<track::Track> tracks = testing::draw_tracks(truth, rng, 60, 80, true, true);
    SldsModel model;
    FitOptions options;
    options.max_iterations = 40;
    options.tolerance = 0.0;
    options.per_phone_output_noise = per_phone;
    model.fit(tracks, options);
    const std::vector<double>& history = model.training_log_likelihoods();
    ASSERT_EQ(history.size(), 40u);
    for (std::size_t i = 1; i < history.size(); ++i)
      EXPECT_GE(history[i], history[i - 1] - 1e-9 * std::abs(history[i])) << "iteration " << i;
    EXPECT_GT(history.back() - history.front(), 1.0);
  }
}

TEST(Slds, RecoversTheMeanTrajectoryOfAKnownSystem) {
  std::mt19937_64 rng(12);
  TrueLinearModel truth = TrueLinearModel::random(rng, 8, 0.3, 0.15);
  const std::vector<track::Track> tracks = testing::draw_tracks(truth, rng, 200, 90, true, true);
  SldsModel model;
  FitOptions options;
  options.max_iterations = 100;
  model.fit(tracks, options);
  EXPECT_LT(testing::worst_generation_error(model, truth, rng, 5), 0.10);
}

TEST(Slds, KalmanLikelihoodWithoutProcessNoiseIsTheDpdsLikelihood) {
  // A DPDS is an SLDS with Q = 0 and a known first state (Sigma = 0): with the DPDS's first-frame
  // noise set to R, the Kalman filter's likelihood must be eq. 1's.
  std::mt19937_64 rng(13);
  TrueLinearModel truth = TrueLinearModel::random(rng, 3, 0.3, 0.0);
  const std::vector<track::Track> tracks = testing::draw_tracks(truth, rng, 30, 60, false, true);
  DpdsModel fitted;
  fitted.fit(tracks, FitOptions{});
  nlohmann::json dpds_json = fitted.to_json();
  nlohmann::json slds_json = dpds_json;
  slds_json["kind"] = "slds";
  slds_json["output_noise"] = "shared";
  for (auto& [name, phone] : dpds_json["phones"].items()) phone["first_variance"] = dpds_json["output_variance"];
  for (auto& [name, phone] : slds_json["phones"].items()) {
    phone["process_variance"] = std::vector<double>(3, 1e-200);
    phone["first_variance"] = std::vector<double>(3, 1e-200);
    phone["output_variance"] = slds_json["output_variance"];
  }
  DpdsModel dpds;
  dpds.from_json(dpds_json, "dpds");
  SldsModel slds;
  slds.from_json(slds_json, "slds");
  for (const track::Track& track : tracks) EXPECT_NEAR(slds.log_likelihood(track), dpds.log_likelihood(track), 1e-9);
}

TEST(ArHmm, RecoversTheMeanTrajectoryOfAKnownProcess) {
  std::mt19937_64 rng(14);
  TrueLinearModel truth = TrueLinearModel::random(rng, 16, 0.0, 0.2);
  const std::vector<track::Track> tracks = testing::draw_tracks(truth, rng, 250, 90, true, false);
  for (const bool full : {false, true}) {
    ArHmmModel model;
    FitOptions options;
    options.full_transition = full;
    model.fit(tracks, options);
    std::mt19937_64 test_rng(15);
    EXPECT_LT(testing::worst_generation_error(model, truth, test_rng, 5), 0.10) << (full ? "full" : "diagonal");
  }
}

TEST(Hmm, GeneratesEachPhoneMeanExactly) {
  std::mt19937_64 rng(16);
  TrueLinearModel truth = TrueLinearModel::random(rng, 5, 0.3, 0.0);
  const std::vector<track::Track> tracks = testing::draw_tracks(truth, rng, 80, 80, false, true);
  HmmModel model;
  model.fit(tracks, FitOptions{});
  // The closed form: the average of the frames of each phone.
  PhoneMatrix sum = PhoneMatrix::Zero(static_cast<Eigen::Index>(phonetics::kPhoneCount), 5);
  std::vector<double> count(phonetics::kPhoneCount, 0.0);
  for (const track::Track& track : tracks)
    for (std::size_t t = 0; t < track.frames(); ++t) {
      sum.row(track.phones[t]) += track.features.row(static_cast<Eigen::Index>(t));
      count[track.phones[t]] += 1.0;
    }
  const std::vector<phonetics::PhoneId> phones = testing::random_phones(rng, 100);
  FeatureMatrix exact(static_cast<Eigen::Index>(phones.size()), 5);
  for (std::size_t t = 0; t < phones.size(); ++t)
    exact.row(static_cast<Eigen::Index>(t)) = sum.row(phones[t]) / count[phones[t]];
  EXPECT_LT(testing::relative_rms(model.most_likely(phones, Generation::plain), exact), 1e-12);
}

class ModelFiles : public lipmotion::testing::TempDirTest {};

TEST_F(ModelFiles, EveryKindRoundTripsExactly) {
  std::mt19937_64 rng(17);
  TrueLinearModel truth = TrueLinearModel::random(rng, 3, 0.3, 0.1);
  const std::vector<track::Track> tracks = testing::draw_tracks(truth, rng, 40, 60, true, true);
  const std::vector<phonetics::PhoneId> phones = testing::random_phones(rng, 50);
  struct Case {
    ModelKind kind;
    bool full;
    bool per_phone = false;
  };
  for (const Case c : {Case{ModelKind::dpds, false}, Case{ModelKind::dpds, false, true}, Case{ModelKind::dpds, true},
                       Case{ModelKind::slds, false}, Case{ModelKind::slds, false, true}, Case{ModelKind::brand, false},
                       Case{ModelKind::brand, true}, Case{ModelKind::hmm, false}, Case{ModelKind::arhmm, false},
                       Case{ModelKind::arhmm, true}}) {
    auto model = make_model(c.kind);
    FitOptions options;
    options.full_covariance = c.full && c.kind == ModelKind::brand;
    options.full_transition = c.full && c.kind != ModelKind::brand;
    if (c.kind == ModelKind::dpds || c.kind == ModelKind::slds) options.per_phone_output_noise = c.per_phone;
    options.max_iterations = 20;
    model->fit(tracks, options);
    const auto path =
        temp(std::string(kind_name(c.kind)) + (c.full ? "_full" : "") + (c.per_phone ? "_r" : "") + ".json");
    save_model(*model, path);
    const auto loaded = load_model(path);
    EXPECT_EQ(loaded->kind(), c.kind);
    EXPECT_EQ(loaded->to_json(), model->to_json()) << kind_name(c.kind);
    EXPECT_EQ(loaded->most_likely(phones), model->most_likely(phones)) << kind_name(c.kind);
    EXPECT_DOUBLE_EQ(loaded->log_likelihood(tracks[0]), model->log_likelihood(tracks[0])) << kind_name(c.kind);
    std::mt19937_64 a(5), b(5);
    EXPECT_EQ(loaded->sample(phones, a), model->sample(phones, b)) << kind_name(c.kind);
  }
}

TEST_F(ModelFiles, NoKindWritesAModelItCannotReadBack) {
  // One value of about 1e155 in a track made the variances overflow and the JSON hold null. The
  // track reader now refuses such values; training and saving must hold without it.
  std::mt19937_64 rng(23);
  TrueLinearModel truth = TrueLinearModel::random(rng, 2, 0.3, 0.1);
  std::vector<track::Track> tracks = testing::draw_tracks(truth, rng, 20, 60, true, true);
  tracks[3].features(10, 1) = 1e155;
  for (const ModelKind kind : {ModelKind::dpds, ModelKind::slds, ModelKind::brand, ModelKind::hmm, ModelKind::arhmm}) {
    const auto path = temp(std::string(kind_name(kind)) + ".json");
    auto model = make_model(kind);
    FitOptions options;
    options.max_iterations = 5;
    try {
      model->fit(tracks, options);
      save_model(*model, path);
    } catch (const Error& e) {
      EXPECT_FALSE(std::filesystem::exists(path)) << kind_name(kind) << ": " << e.what();
      continue;
    }
    EXPECT_NO_THROW(load_model(path)) << kind_name(kind);
  }
}

TEST_F(ModelFiles, CorruptFilesAreClearErrors) {
  std::mt19937_64 rng(18);
  TrueLinearModel truth = TrueLinearModel::random(rng, 2, 0.3, 0.0);
  DpdsModel model;
  model.fit(testing::draw_tracks(truth, rng, 30, 60, false, true), FitOptions{});
  const std::string good = model.to_json().dump();
  const auto expect_error = [&](const std::string& text, const std::string& fragment) {
    const auto path = temp("bad.json");
    std::ofstream(path) << text;
    try {
      load_model(path);
      ADD_FAILURE() << "loaded: " << fragment;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("bad.json"), std::string::npos) << e.what();
    }
  };
  expect_error("", "invalid JSON");
  expect_error(good.substr(0, good.size() / 2), "invalid JSON");
  expect_error("[1, 2]", "no \"kind\"");
  nlohmann::json j = nlohmann::json::parse(good);
  j["kind"] = "lstm";
  expect_error(j.dump(), "unknown model kind");
  j = nlohmann::json::parse(good);
  j["version"] = 99;
  expect_error(j.dump(), "version 99");
  j = nlohmann::json::parse(good);
  j["phones"]["SIL"]["a"][0] = 1.5;
  expect_error(j.dump(), "unstable");
  j = nlohmann::json::parse(good);
  j["phones"]["SIL"]["nu"] = {1.0};
  expect_error(j.dump(), "expected an array of 2 numbers");
  j = nlohmann::json::parse(good);
  j["output_variance"][1] = -1.0;
  expect_error(j.dump(), "positive");
  j = nlohmann::json::parse(good);
  j["phones"].erase("AA");
  expect_error(j.dump(), "phone AA has no parameters");
  j = nlohmann::json::parse(good);
  j["backoff"]["AA"] = "XX";
  expect_error(j.dump(), "bad backoff");
  j = nlohmann::json::parse(good);
  j["dim"] = 100000;
  expect_error(j.dump(), "\"dim\" must be an integer from 1 to 1024");
  EXPECT_THROW(load_model(temp("missing.json")), Error);
}

TEST(Training, RejectsBadTracksClearly) {
  std::mt19937_64 rng(19);
  TrueLinearModel truth = TrueLinearModel::random(rng, 3, 0.3, 0.0);
  std::vector<track::Track> tracks = testing::draw_tracks(truth, rng, 3, 40, false, true);
  const std::vector<std::filesystem::path> names{"a.track.csv", "b.track.csv", "c.track.csv"};
  const auto message = [&](std::vector<track::Track> bad) {
    try {
      DpdsModel().fit(bad, FitOptions{}, names);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  std::vector<track::Track> narrow = tracks;
  narrow[1].features = narrow[1].features.leftCols(2).eval();
  EXPECT_NE(message(narrow).find("b.track.csv: track has 2 features per frame but a.track.csv has 3"),
            std::string::npos)
      << message(narrow);
  std::vector<track::Track> nan = tracks;
  nan[2].features(5, 1) = std::nan("");
  EXPECT_NE(message(nan).find("c.track.csv: frame 5 feature y1 is not a finite number"), std::string::npos)
      << message(nan);
  std::vector<track::Track> unlabelled = tracks;
  unlabelled[0].phones[3] = phonetics::kNoPhone;
  EXPECT_NE(message(unlabelled).find("a.track.csv: frame 3 has no phone label"), std::string::npos);
  std::vector<track::Track> other_rate = tracks;
  other_rate[1].fps = FrameRate{30, 1};
  EXPECT_NE(message(other_rate).find("30 fps"), std::string::npos);
  EXPECT_NE(message({}).find("no training tracks"), std::string::npos);
}

TEST(Training, RarePhonesBackOffToTheirArticulatoryNeighbours) {
  std::mt19937_64 rng(20);
  TrueLinearModel truth = TrueLinearModel::random(rng, 2, 0.3, 0.0);
  std::vector<track::Track> tracks = testing::draw_tracks(truth, rng, 40, 60, false, true);
  // Make ZH rare (3 frames) and remove OY entirely: ZH goes to SH (which differs only in voicing).
  const phonetics::PhoneId zh = phonetics::parse_phone("ZH"), sh = phonetics::parse_phone("SH"),
                           oy = phonetics::parse_phone("OY");
  std::size_t rare = 0;
  for (track::Track& track : tracks)
    for (phonetics::PhoneId& p : track.phones) {
      if (p == zh && ++rare > 3) p = 0;
      if (p == oy) p = 1;
    }
  for (const ModelKind kind : {ModelKind::dpds, ModelKind::slds, ModelKind::brand, ModelKind::hmm, ModelKind::arhmm}) {
    auto model = make_model(kind);
    FitOptions options;
    options.max_iterations = 10;
    model->fit(tracks, options);
    EXPECT_EQ(model->parents()[zh], sh) << kind_name(kind);
    EXPECT_NE(model->parents()[oy], oy) << kind_name(kind);
    EXPECT_EQ(model->parents()[0], 0) << kind_name(kind);
    // Generating a backed-off phone gives the parent's frames; an unfitted diphthong its parts'.
    EXPECT_EQ(model->most_likely(std::vector<phonetics::PhoneId>(10, zh)),
              model->most_likely(std::vector<phonetics::PhoneId>(10, sh)))
        << kind_name(kind);
    std::vector<phonetics::PhoneId> parts(3, phonetics::parse_phone("OW"));
    parts.resize(10, phonetics::parse_phone("IY"));
    EXPECT_EQ(model->most_likely(std::vector<phonetics::PhoneId>(10, oy)), model->most_likely(parts))
        << kind_name(kind);
    EXPECT_THROW(model->most_likely(std::vector<phonetics::PhoneId>{phonetics::kNoPhone}), Error);
  }
}

TEST(Streams, CausalModelsStreamExactlyTheirPlainMostLikelyTrajectory) {
  std::mt19937_64 rng(21);
  TrueLinearModel truth = TrueLinearModel::random(rng, 4, 0.3, 0.1);
  const std::vector<track::Track> tracks = testing::draw_tracks(truth, rng, 40, 60, true, true);
  const std::vector<phonetics::PhoneId> phones = testing::random_phones(rng, 90);
  for (const ModelKind kind : {ModelKind::dpds, ModelKind::slds, ModelKind::hmm, ModelKind::arhmm}) {
    auto model = make_model(kind);
    FitOptions options;
    options.max_iterations = 10;
    model->fit(tracks, options);
    auto stream = model->stream(Generation::plain);
    EXPECT_EQ(stream->latency(), 0u);
    FeatureMatrix streamed(static_cast<Eigen::Index>(phones.size()), 4);
    for (std::size_t t = 0; t < phones.size(); ++t) {
      stream->push(phones[t]);
      ASSERT_TRUE(stream->pop(streamed.row(static_cast<Eigen::Index>(t)).data()));
      ASSERT_FALSE(stream->pop(streamed.row(static_cast<Eigen::Index>(t)).data()));
    }
    stream->finish();
    EXPECT_EQ(streamed, model->most_likely(phones, Generation::plain)) << kind_name(kind);
  }
}

}  // namespace
}  // namespace lipmotion::dynamics
