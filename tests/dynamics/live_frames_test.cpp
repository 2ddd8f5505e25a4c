#include "dynamics/live_frames.hpp"

#include <gtest/gtest.h>

#include "core/error.hpp"
#include "phonetics/frame_labels.hpp"
#include "support/test_support.hpp"

namespace lipmotion::dynamics {
namespace {

const std::vector<phonetics::PhoneInterval> kBinBlue = {{phonetics::kSilence, 0.0, 0.3},
                                                        {*phonetics::find_phone("B"), 0.3, 0.38},
                                                        {*phonetics::find_phone("IH"), 0.38, 0.5},
                                                        {*phonetics::find_phone("N"), 0.5, 0.6},
                                                        {*phonetics::find_phone("B"), 0.6, 0.68},
                                                        {*phonetics::find_phone("L"), 0.68, 0.76},
                                                        {*phonetics::find_phone("UW"), 0.76, 0.95},
                                                        {phonetics::kSilence, 0.95, 1.4}};

// The shipped speaker's model, its frames taken as they come after every interval.
TEST(LiveFrames, GivesTheModelsMostLikelyPathFrameByFrame) {
  const auto model = load_model(testing::shipped_model_file("dpds.json"));
  const FrameRate fps{25, 1};
  LiveFrames live(*model, fps, Generation::motion_filtered);
  std::vector<phonetics::PhoneId> phones;
  std::vector<double> values;
  Eigen::VectorXd frame(model->dim());
  phonetics::PhoneId phone = phonetics::kNoPhone;
  const auto take = [&] {
    while (live.pop(phone, frame.data())) {
      phones.push_back(phone);
      values.insert(values.end(), frame.data(), frame.data() + frame.size());
    }
  };
  for (const phonetics::PhoneInterval& interval : kBinBlue) {
    live.add(interval);
    take();
  }
  EXPECT_GT(phones.size(), 20u) << "most frames come before the end of the input";
  live.finish();
  take();
  const std::vector<phonetics::PhoneId> expected_phones = phonetics::label_frames(kBinBlue, fps, 35);
  ASSERT_EQ(phones, expected_phones);
  EXPECT_EQ(live.frames_out(), phones.size());
  const FeatureMatrix expected = model->most_likely(expected_phones, Generation::motion_filtered);
  const Eigen::Map<const FeatureMatrix> got(values.data(), expected.rows(), expected.cols());
  EXPECT_LT((got - expected).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(LiveFrames, AGapWithoutAPhoneIsAnErrorNamingTheFrame) {
  const auto model = load_model(testing::shipped_model_file("dpds.json"));
  LiveFrames live(*model, FrameRate{25, 1}, Generation::plain);
  live.add({phonetics::kSilence, 0.0, 0.2});
  try {
    live.add({phonetics::kSilence, 0.5, 0.7});
    FAIL() << "no error for the gap";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("frame 5"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace lipmotion::dynamics
