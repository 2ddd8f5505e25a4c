// The face model as the page draws it (docs/SERVE.md, "The face pack"): fetched once, then each
// frame is drawn in the browser from the face's combined parameters alone. The pack holds the
// mesh's points in the picture as a mean plus one column per parameter (the shape model composed
// with the mean frame's pose), the texture as a mean colour plus one column per parameter (the
// typical lighting folded in, each column quantised to 16 bits with its own scale), where each
// texture pixel lies in the reference frame, the triangles, and the picture they are drawn on.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "face/aam_model.hpp"

namespace lipmotion::serve {

inline constexpr char kFacePackMagic[8] = {'L', 'M', 'F', 'A', 'C', 'E', '0', '1'};

// The pack's bytes: the magic, a little-endian u32 length, a JSON header (padded with spaces to
// a multiple of 4 bytes) naming each array's offset from the end of the header, then the arrays.
std::string make_face_pack(const face::AamModel& model);

// The mesh points in the picture and the raw colours (0..255, before clamping) that the pack
// gives for `combined`: what the page computes, for tests against the model itself.
struct DecodedFace {
  std::vector<double> points;  // x0 y0 x1 y1 …
  std::vector<float> texture;  // RGB per texture pixel
};
DecodedFace decode_face_pack(const std::string& pack, const Eigen::VectorXd& combined);

}  // namespace lipmotion::serve
