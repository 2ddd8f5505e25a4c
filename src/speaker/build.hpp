// `lipmotion speaker build`: from a folder of a person's recordings to a speaker folder that
// animates (docs/SPEAKERS.md). The build is a sequence of named passes over a work cache
// (work_cache.hpp) in the work folder (SPEAKER_DIR/work/, or a plan's):
//   collect     the clips, their transcripts and checksums; a spread of them held out (clips.json)
//   aligner     the speaker's aligner, trained on the training clips' transcripts
//   annotate    dlib's landmarks on a sample of the training clips' frames
//   face        the face model (AAM) built from them
//   align       every clip's words and phones (per clip)
//   track       every clip's face parameters, labelled with its phones (per clip)
//   dynamics    the dynamics models, trained on the training clips whose face was never lost
//   face extras the mouth calibration and head motion, from the clean training tracks
//   blinks      each training clip's eyes (dlib over every frame; per clip), then the blinks
//               learnt from them for the face model (blinks.json), or why there are none
//   measure     the held-out clips generated from their phones, against their tracks
//   install     the models copied into the speaker folder
//   report      report/: the report card, its figures and preview.mp4
//   manifest    speaker.json: what the speaker holds, from which inputs, with which options
// `speaker plan` runs the passes up to face and writes the per-clip passes as one command per clip
// (`speaker clip`) for a scheduler; `speaker build --from` then finds them done.
// Per-clip passes run on `jobs` threads. A clip that cannot be used (no transcript that fits,
// refused by the aligner, no face) is reported with its reason and left out, never fatal.
// Every pass is a function of its inputs alone, so a killed build run again ends with the same
// speaker, byte for byte, redoing only unfinished work.
#pragma once

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "dynamics/model.hpp"

namespace lipmotion::speaker {

struct SpeakerBuildOptions {
  std::vector<std::filesystem::path> inputs;  // media files, or folders searched recursively
  std::filesystem::path transcripts;          // folder of ID.txt / .align / .json / .TextGrid / .lab
                                              // (default: beside each media file)
  std::filesystem::path output;               // the speaker folder
  std::vector<dynamics::ModelKind> models{dynamics::ModelKind::dpds};
  std::optional<std::size_t> held_out;  // clips held out to measure the speaker; default
                                        // a tenth of them, at least 1 and at most 20
  std::filesystem::path held_out_list;  // or: a file naming them, one ID a line
  int annotate_frames = 400;            // frames in the face model's training sample
  // The aligner is MAP-adapted from this prior speaker's aligner (align::AlignerTrainTask::
  // adapt_from): a few minutes of speech are too little for a flat start. Empty: the shipped
  // speaker's (find_shipped_speaker()); with `adapt` false, a flat start.
  std::filesystem::path aligner_prior;
  bool adapt = true;
  // A flat-start aligner's recipe (with `adapt` false; an adapted one keeps its prior's): an HTK
  // config file over the default MFCC analysis, and sp between words in training or not.
  std::filesystem::path aligner_config;
  bool short_pause = true;
  bool preview = true;  // report/preview.mp4
  // The work folder: SPEAKER_DIR/work by default; a plan's (JOBS_DIR/work) with --from.
  std::filesystem::path work;
  void validate() const;
  std::filesystem::path work_dir() const { return work.empty() ? output / "work" : work; }
};

// The options a plan was made with, kept in JOBS_DIR/plan.json for `speaker clip` and
// `speaker build --from`.
void write_plan_options(const std::filesystem::path& jobs_dir, const SpeakerBuildOptions& options);
// Those options, with `output` left empty and `work` set to JOBS_DIR/work.
SpeakerBuildOptions read_plan_options(const std::filesystem::path& jobs_dir);

enum class ClipRole { train, held_out };

struct ClipResult {
  std::string id;
  std::filesystem::path media, transcript;
  ClipRole role = ClipRole::train;
  double seconds = 0;  // the audio's length
  bool aligned = false;
  double alignment_score = 0;  // the aligner's per-frame score (its confidence)
  // How near the aligner came to refusing the transcript (Alignment::TranscriptFit::share_of_limit).
  std::optional<double> transcript_fit;
  std::size_t frames = 0, lost_frames = 0;
  double face_residual = 0;           // mean unexplained texture of the fitted frames
  std::optional<std::size_t> blinks;  // the blinks in its eyes (training clips whose eyes were read)
  bool used = false;                  // in the dynamics' training (train) or measurement (held out)
  std::string problem;                // why the clip was left out, or what is wrong with it
};

// The dynamics models' figures on the held-out clips: generated from the clips' phones, against
// their tracks (eval/metrics.hpp), and the L1 error relative to the clips' own spread (the mean
// absolute deviation of their features from their mean).
struct HeldOutFigures {
  std::string model;
  std::size_t clips = 0, frames = 0;
  double l1 = 0, relative_l1 = 0, rms = 0, velocity_ratio = 0, acceleration_ratio = 0, correlation = 0;
};

// The blinks learnt from the training clips (blinks.json), or why the speaker has none.
struct BlinkFigures {
  bool learnt = false;
  std::size_t clips = 0, frames = 0, blinks = 0;  // clips and frames where dlib found the eyes; blinks in them
  double rate_per_minute = 0, duration_mean = 0, duration_sd = 0;  // the durations in seconds
  std::string problem;                                             // why there is no blinks.json
  std::vector<std::string> without_eyes;                           // training clips that showed no eyes: "ID: why"
};

struct SpeakerBuildReport {
  std::vector<ClipResult> clips;
  std::vector<HeldOutFigures> held_out;
  BlinkFigures blinks;
  std::filesystem::path speaker_dir;
  std::string summary() const;  // one line
};

SpeakerBuildReport build_speaker(const SpeakerBuildOptions& options);

struct SpeakerPlan {
  std::filesystem::path jobs;  // JOBS_DIR/jobs.txt: one command line per clip
  std::size_t clips = 0;
};
// The passes up to face into JOBS_DIR/work, then the per-clip commands. `lipmotion` is the
// program the command lines run (this one, by its absolute path).
SpeakerPlan plan_speaker(const SpeakerBuildOptions& options, const std::filesystem::path& jobs_dir,
                         const std::filesystem::path& lipmotion);

// One clip's per-clip passes (align, track, and a training clip's eyes) in a plan's work folder: what a line of
// jobs.txt runs. Error when the clip is not in the plan; a clip that cannot be used is recorded, not an error.
void build_clip(const std::filesystem::path& jobs_dir, const std::string& id);

}  // namespace lipmotion::speaker
