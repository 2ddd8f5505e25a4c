// The shared type of every feature sequence (MFCC, face parameters): one row per frame,
// row-major so that a frame is contiguous.
#pragma once

#include <Eigen/Core>

namespace lipmotion {

using FeatureMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

}  // namespace lipmotion
