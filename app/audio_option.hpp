// The recordings behind tracks, for the dynamics models' audio conditioning
// (dynamics/audio_conditioning.hpp), bound the same way by train and evaluate (--audio FOLDER…: the
// media files the tracks were made from, found by the track's ID) and by generate (--audio FILE:
// the speech itself).
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "align/recording_features.hpp"
#include "audio/video_frame_features.hpp"
#include "dynamics/tasks.hpp"
#include "eval/folds.hpp"

namespace lipmotion::cli {

inline constexpr const char* kTrackAudioHelp =
    "Folders (or files) of the recordings the tracks were made from, found by the track's ID (ID.mpg, ID.wav …): "
    "the models also learn their audio conditioning (docs/DYNAMICS.md)";

inline dynamics::TrackAudio track_audio(const std::vector<std::filesystem::path>& roots) {
  auto recordings = std::make_shared<const align::RecordingFeatures>(roots);
  return {std::string(audio::kVideoFrameFeaturesName),
          [recordings](const std::filesystem::path& file, const track::Track& track) {
            return recordings->features(eval::sequence_id(file), track.fps, track.frames());
          }};
}

inline dynamics::SpeechAudio speech_audio(const std::filesystem::path& recording) {
  return {std::string(audio::kVideoFrameFeaturesName), [recording](const FrameRate& fps, std::size_t frames) {
            return audio::video_frame_features(recording, fps, frames);
          }};
}

}  // namespace lipmotion::cli
