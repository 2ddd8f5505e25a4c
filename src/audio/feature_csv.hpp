// MFCC as CSV (docs/FORMATS.md, "MFCC features"): a header `t,c1,...,c12,c0` (delta columns d_c1 ..., accelerations
// a_c1 ...), then one row per frame with t = the frame's start in seconds.
#pragma once

#include <filesystem>
#include <iosfwd>
#include <string>
#include <vector>

#include "audio/mfcc.hpp"

namespace lipmotion::audio {

void write_feature_csv(std::ostream& out, const FeatureMatrix& features, const std::vector<std::string>& columns,
                       double frame_period_seconds);
void write_feature_csv(const std::filesystem::path& path, const FeatureMatrix& features,
                       const std::vector<std::string>& columns, double frame_period_seconds);  // atomic

}  // namespace lipmotion::audio
