// A long recording cut into utterances at its subtitle cues: each cue becomes a clip of its own,
// DIR/ID_NNN.mp4 (the cue's frames and sound, re-encoded) beside DIR/ID_NNN.txt (its words), so that
// the rest of the build sees ordinary clips.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "speaker/subtitles.hpp"

namespace lipmotion::speaker {

struct Segment {
  std::string id;  // the recording's ID, "_", the cue's number from 001
  std::filesystem::path media, transcript;
};

// Cuts `media` at `cues` into `dir`, in one decoding pass; cues that hold no video frame are left
// out. Each file is written atomically.
std::vector<Segment> cut_at_cues(const std::filesystem::path& media, const std::vector<Cue>& cues,
                                 const std::filesystem::path& dir);

}  // namespace lipmotion::speaker
