// The report card of a speaker build, SPEAKER_DIR/report/:
//   report.md    for a person: the clips used and left out (with why), alignment confidence,
//                face-fit residuals and lost frames per clip, the dynamics' held-out errors and
//                motion ratios, the figures, and the blinks learnt (or why there are none)
//   report.json  the same for programs
//   clips.csv    one row per clip
//   held_out.png a held-out clip's leading face parameters, tracked and generated (gnuplot)
//   preview.mp4  that clip re-animated from its sound (right) beside its tracked face (left), with
//                its sound
// Nothing in it depends on the machine or the time, so a rebuild writes the same files.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "dynamics/model.hpp"
#include "speaker/build.hpp"

namespace lipmotion::speaker {

struct PreviewClip {
  std::string id;
  std::filesystem::path media, alignment, track;
};

struct ReportInputs {
  std::filesystem::path dir;         // report/
  std::filesystem::path face_model;  // the speaker's face.aam
  std::vector<dynamics::ModelKind> models;
  std::optional<PreviewClip> preview;  // a held-out clip, when there is one
  bool write_preview = true;
};

void write_report(const SpeakerBuildReport& report, const ReportInputs& inputs);

}  // namespace lipmotion::speaker
