// lipmotion listen: speech in (raw PCM on stdin, or --input MEDIA), the recognised phones out as
// "START END PHONE" lines, each written as soon as it is decided, for `lipmotion stream`.
#include <iostream>
#include <memory>

#include "align/listen.hpp"
#include "command.hpp"
#include "speaker_option.hpp"

namespace lipmotion::cli {
namespace {

Runner setup(CLI::App& app) {
  auto task = std::make_shared<align::ListenTask>();
  auto rate = std::make_shared<int>(16000);
  app.footer(
      "Input: raw signed 16-bit little-endian mono PCM on stdin (e.g. arecord -q -f S16_LE -r 16000 -c 1), or\n"
      "--input MEDIA fed through the same streaming path. Output, one phone a line in time order: START END PHONE\n"
      "(seconds from the first sample, the 41-phone set, neighbouring silences merged), each line flushed once every\n"
      "surviving Viterbi path agrees on it, or --lag frames after its end at the latest. The end of the input writes\n"
      "the rest. Exact zeros (a muted microphone) are silence. Audio that scores far below the speaker's training\n"
      "utterances (another voice, noise that is not stationary) is written as SIL, with one warning on stderr.\n"
      "Example: arecord -q -f S16_LE -r 16000 -c 1 | lipmotion listen | lipmotion stream --model M --fps 25");
  auto models = ModelOptions::add_to(app);
  models->add(app, "--aligner", task->model, SpeakerModel::aligner, "Aligner model");
  auto* rate_option = app.add_option("--rate", *rate, "Sample rate of the PCM on stdin, Hz (default 16000)");
  app.add_option("--input", task->input, "Read this audio or video file instead of stdin");
  app.add_option("--lag", task->recognizer.max_lag_frames,
                 "Most frames (10 ms) a phone's end may wait for the decision")
      ->capture_default_str();
  app.add_option("--lm-scale", task->recognizer.loop.language_model_scale, "Phone bigram weight")
      ->capture_default_str();
  app.add_option("--insertion-penalty", task->recognizer.loop.phone_insertion_log_penalty,
                 "Log-probability added per phone")
      ->capture_default_str();
  app.add_option("--cmn-prior-frames", task->recognizer.mean.prior_frames,
                 "Weight in frames of the cepstral mean's prior (the opening frames minus the model's silence)")
      ->capture_default_str();
  app.add_option("--cmn-window", task->recognizer.mean.window_frames,
                 "Time constant, in frames, of the running cepstral mean")
      ->capture_default_str();
  app.add_option("--digital-gap", task->recognizer.digital_gap_frames,
                 "Frames of digital silence (exact zeros) after sound taken as a gap inside speech (no evidence);\n"
                 "a longer run is silence (a pause, a muted microphone), as are zeros before the first sound")
      ->capture_default_str();
  app.add_flag(
      "!--no-score-check", task->recognizer.score_check.enabled,
      "Write what the path says even where the audio scores far below the speaker's (see --max-score-deviations)");
  app.add_option("--max-score-deviations", task->recognizer.score_check.max_score_deviations,
                 "Write SIL (and warn once) while the decided path's mean log-likelihood per frame over the last\n"
                 "--score-window frames with sound is more than this many standard deviations of the aligner's\n"
                 "training utterances below their mean (recognize refuses such audio); resumes when it recovers")
      ->capture_default_str();
  app.add_option("--score-window", task->recognizer.score_check.window_frames,
                 "Frames with sound (10 ms) over which the score check averages; a window not yet full is judged\n"
                 "from an eighth of it on, its threshold's distance below the mean widened by sqrt(window / frames)")
      ->capture_default_str();
  app.add_option("--report", task->report, "Also write JSON: each phone with the audio time it was decided at, speed");
  return [=]() {
    models->resolve();
    if (rate_option->count() > 0) task->rate = *rate;
    std::ios::sync_with_stdio(false);
    align::run_listen(*task, 0, std::cout);
  };
}

const bool registered = register_command("listen", setup);

}  // namespace
}  // namespace lipmotion::cli
