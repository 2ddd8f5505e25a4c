// A frame-synchronous face track (docs/FORMATS.md, "Tracks"): frame rate, one phone per frame, and the face
// features (one row per frame). The unit of training data for the dynamical models.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "core/feature_matrix.hpp"
#include "core/frame_rate.hpp"
#include "phonetics/phone_set.hpp"

namespace lipmotion::track {

struct Track {
  FrameRate fps;
  std::vector<phonetics::PhoneId> phones;  // one per frame; kNoPhone where unlabelled
  FeatureMatrix features;                  // frames x d
  // `# key=value` header lines other than fps, kept in order.
  std::vector<std::pair<std::string, std::string>> metadata;

  std::size_t frames() const { return phones.size(); }
  // The value of a metadata key, or null when the track has none.
  const std::string* find_metadata(std::string_view key) const {
    for (const auto& [name, value] : metadata)
      if (name == key) return &value;
    return nullptr;
  }
  Eigen::Index dim() const { return features.cols(); }
};

}  // namespace lipmotion::track
