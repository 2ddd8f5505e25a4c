// The audio features of tracked recordings, found by their ID among media files (as a corpus's,
// align/corpus.hpp: folders searched recursively, ID the file's stem): what train, evaluate and
// generate give the dynamics models' audio conditioning (dynamics/audio_conditioning.hpp) for
// tracks made from those recordings.
#pragma once

#include <cstddef>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "core/feature_matrix.hpp"
#include "core/frame_rate.hpp"

namespace lipmotion::align {

class RecordingFeatures {
 public:
  // Every media file under `roots` (folders or files). Error when two share an ID, or none is found.
  explicit RecordingFeatures(const std::vector<std::filesystem::path>& roots);

  bool has(const std::string& id) const { return media_.contains(id); }
  // audio::video_frame_features() of the recording `id` for a track of `frames` frames at `fps`.
  // Error naming the file when there is none of that ID, it cannot be decoded, or its sound is
  // shorter than the track by more than a frame (the track was not made from it).
  FeatureMatrix features(const std::string& id, const FrameRate& fps, std::size_t frames) const;

 private:
  std::map<std::string, std::filesystem::path> media_;
  std::vector<std::filesystem::path> roots_;
};

}  // namespace lipmotion::align
