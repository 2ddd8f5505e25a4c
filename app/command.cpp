#include "command.hpp"

#include <cstdio>
#include <cstdlib>

namespace lipmotion::cli {
namespace {

// The subcommands in the pipeline's order, as `lipmotion --help` lists them: a group (aam,
// aligner …) takes the place of its first command.
std::vector<Command>& table() {
  static std::vector<Command> commands = {
      {"speaker build", "A speaker (aligner, face and dynamics models, report) from a person's recordings", {}},
      {"speaker plan", "The per-clip work of a speaker build as commands for a scheduler (GNU parallel, Slurm)", {}},
      {"speaker clip", "One clip's work of a speaker plan (a line of its jobs.txt)", {}},
      {"aligner train", "Train a speaker's phone aligner from transcribed recordings", {}},
      {"mfcc", "HTK MFCC of audio or video files (.mfc/.htk or .csv)", {}},
      {"align", "Align a transcript's words and phones to speech", {}},
      {"aligner evaluate", "Measure an aligner against reference alignments", {}},
      {"recognize", "Recognise the phones of speech without a transcript", {}},
      {"listen", "Recognise phones live from an audio stream, for lipmotion stream", {}},
      {"phones", "Print each word's pronunciations (CMUdict)", {}},
      {"labels", "Convert alignments (.json .lab .TextGrid .align) or label frames by voting", {}},
      {"aam annotate", "Annotate a sample of video frames with dlib's 68 landmarks", {}},
      {"aam build", "Build the face model (AAM) from annotated images", {}},
      {"aam track", "Fit the face model to every frame of a video", {}},
      {"aam render", "Render a track of face parameters as video", {}},
      {"aam inspect", "Picture the face model's mean and leading modes", {}},
      {"aam preview", "Picture a tracked video: frames, reconstructions, landmarks", {}},
      {"aam evaluate", "Measure the face model against dlib on held-out videos", {}},
      {"aam head-motion", "Learn a speaker's head motion from tracked poses", {}},
      {"aam blinks", "Learn a speaker's blinks from its videos (dlib's eye aspect ratio)", {}},
      {"train", "Train a dynamical face model (dpds, slds, brand, hmm, arhmm) on tracks", {}},
      {"generate", "Generate face features for phone labels with a trained model", {}},
      {"stream", "Stream face features for timed phone labels read from stdin", {}},
      {"evaluate", "Cross-validate dynamical models on tracks: errors, likelihoods, intervals, figures", {}},
      {"export calibrate", "Calibrate the exports' mouth measures on a speaker's tracks", {}},
      {"say", "Speak text with eSpeak NG into a WAV file and its alignment", {}},
      {"animate", "Speech (text, or recorded audio) to face animation and video, in one command", {}},
      {"survey prepare", "Build a forced-choice test from a pool of videos (one per clip and method)", {}},
      {"survey serve", "Run the forced-choice test as a web page; answers go into SQLite", {}},
      {"survey analyse", "Tabulate a forced-choice test: Table 1, shares judged real, sign tests", {}},
      {"serve", "A live web page: type, talk or upload, and watch the speaker's face say it", {}},
      {"completion", "Print the bash completion script, or the command list", {}},
  };
  return commands;
}

}  // namespace

bool register_command(const std::string& name, Setup setup) {
  for (Command& command : table()) {
    if (command.name != name) continue;
    command.setup = std::move(setup);
    return true;
  }
  std::fprintf(stderr, "lipmotion: internal error: the command '%s' is not in app/command.cpp's table\n", name.c_str());
  std::abort();
}

const std::vector<Command>& registered_commands() { return table(); }

}  // namespace lipmotion::cli
