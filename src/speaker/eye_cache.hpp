// One clip's blink evidence (face::observe_eyes) kept in a speaker's work cache, so that a build
// given more clips, or a new face model, runs dlib over the new clips' frames only. ID.eyes.json:
//   {"format": "lipmotion-eyes", "version": 1, "fps": "25", "ratios": [r, …, null, …],
//    "closed_and_open": [{"closed": FRAME, "open": FRAME}, …]}
// FRAME: {"frame": index, "x": x0, "y": y0, "points": [x, y, …] (dlib's 68), "image": file name},
// the image a PNG beside it (ID.eyes.N.closed.png, ID.eyes.N.open.png). Numbers are written in
// the shortest form that reads back to the same double, so a reused clip learns the same blinks,
// byte for byte; null is a frame without a face.
#pragma once

#include <filesystem>

#include "face/blink_model.hpp"

namespace lipmotion::speaker {

// The JSON file, after its images (the caller records the key after it).
void write_eyes(const std::filesystem::path& file, const face::ClipEyes& eyes);

// Error naming the file when it, or an image it names, is not such a file.
face::ClipEyes read_eyes(const std::filesystem::path& file);

}  // namespace lipmotion::speaker
