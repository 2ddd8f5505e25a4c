// The work behind `lipmotion train`, `generate` and `stream` (docs/DYNAMICS.md): options with their
// checks, and the calls that do it, so that the CLI only binds options.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include "core/frame_rate.hpp"
#include "core/limits.hpp"
#include "dynamics/model.hpp"
#include "track/track.hpp"

namespace lipmotion::dynamics {

// The recordings of tracks, for the models' audio conditioning (audio_conditioning.hpp): the
// audio features of the recipe `recipe`, a row per frame, for a track read from `file`. Set by
// callers that can read audio (align::RecordingFeatures).
struct TrackAudio {
  std::string recipe;
  std::function<FeatureMatrix(const std::filesystem::path& file, const track::Track& track)> features;
};

// The recording of the speech to generate for, likewise: its audio features for the frame rate and
// number of frames asked.
struct SpeechAudio {
  std::string recipe;
  std::function<FeatureMatrix(const FrameRate& fps, std::size_t frames)> features;
};

// Error unless the model's audio conditioning was learnt on features of `recipe`.
void check_audio_recipe(const DynamicsModel& model, const std::string& recipe, const std::filesystem::path& model_file);

struct TrainOptions {
  ModelKind kind = ModelKind::dpds;
  std::vector<std::filesystem::path> inputs;  // *.track.csv files or folders of them
  std::filesystem::path output;               // MODEL.json
  std::optional<FrameRate> fps;               // for tracks without a `# fps=` line
  FitOptions fit;
  std::optional<TrackAudio> audio;  // the tracks' recordings: the model learns its audio conditioning
  void validate() const;  // UsageError for options the kind does not have
};

// Reads the tracks, fits the model (and its audio conditioning when given the audio), writes it
// atomically (never over an input).
void train_model(const TrainOptions& options);

struct GenerateOptions {
  std::filesystem::path model;
  std::optional<std::filesystem::path> labels;     // HTK .lab
  std::optional<std::filesystem::path> alignment;  // .json (or .TextGrid)
  std::optional<std::filesystem::path> track;      // *.track.csv: its phone column and fps
  std::optional<FrameRate> fps;                    // required unless --track
  bool sample = false;
  std::optional<std::uint64_t> seed;                    // with sample (default 0), or of the residual process
  Generation generation = Generation::motion_filtered;  // plain: the paper's path, unfiltered
  std::optional<SpeechAudio> audio;                     // the speech's, for the audio conditioning
  std::filesystem::path output;                         // OUT.track.csv
  double max_duration = kDefaultMaxDurationSeconds;     // seconds of labels at most
  void validate() const;
};

// Writes the most likely trajectory (or a draw) for the labels, with the voted phone column.
void generate_track(const GenerateOptions& options);

struct StreamOptions {
  std::filesystem::path model;
  FrameRate fps;
  std::optional<std::size_t> lookahead;  // brand only: frames of lookahead (default 25)
  Generation generation = Generation::motion_filtered;
  // Called with each frame as it is written (for the exports kept to the stream's end).
  std::function<void(phonetics::PhoneId, const Eigen::VectorXd&)> on_frame;
  double max_duration = kDefaultMaxDurationSeconds;  // no label may end later (seconds)
  void validate() const;
};

// Reads `START END PHONE` lines (seconds; in order; blank lines and `#` comments skipped) and
// writes the track's header and then each frame's row as soon as it is determined, flushing
// after every row.
void stream_track(const StreamOptions& options, std::istream& in, std::ostream& out);

}  // namespace lipmotion::dynamics
