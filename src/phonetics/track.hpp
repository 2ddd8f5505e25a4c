// A frame-synchronous face track (CONTRACT §5): frame rate, one phone per frame, and the face
// features (one row per frame). The unit of training data for the dynamical models.
#pragma once

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "core/feature_matrix.hpp"
#include "core/frame_rate.hpp"
#include "phonetics/phone_set.hpp"

namespace lipmotion {

struct Track {
  FrameRate fps;
  std::vector<PhoneId> phones;  // one per frame; kNoPhone where unlabelled
  FeatureMatrix features;       // frames x d
  // `# key=value` header lines other than fps, kept in order.
  std::vector<std::pair<std::string, std::string>> metadata;

  std::size_t frames() const { return phones.size(); }
  Eigen::Index dim() const { return features.cols(); }
};

}  // namespace lipmotion
