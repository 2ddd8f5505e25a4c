// The animator exports' options (--cues, --visemes, --blendshapes, --extended-shapes and
// --landmarks-out), bound the same way on animate, generate, stream and aam track.
#pragma once

#include <filesystem>
#include <string>

#include <CLI/CLI.hpp>

#include "export/exports.hpp"

namespace lipmotion::cli {

// Adds the options writing into `request` (which must outlive the parse). `face_model`: where
// --aam goes, for a command that has no face model of its own. `landmarks`: also --landmarks-out
// (aam track has its own, written by the tracker).
inline void add_export_options(CLI::App& app, exports::ExportRequest& request,
                               std::filesystem::path* face_model = nullptr, bool landmarks = true) {
  const std::string group = "Exports (docs/EXPORTS.md)";
  if (face_model != nullptr)
    app.add_option("--aam", *face_model, "With an export: the face model the frames are for (default: the speaker's)")
        ->group(group);
  app.add_option("--cues", request.cues,
                 "Rhubarb Lip Sync mouth cues (.tsv .json .xml, or .dat: Moho switch data at --fps)")
      ->group(group);
  app.add_option("--extended-shapes,--extendedShapes", request.extended_shapes,
                 "With --cues: Rhubarb's extended shapes to use (G H X; \"\" for A-F only)")
      ->capture_default_str()
      ->group(group);
  app.add_option("--visemes", request.visemes, "The 15 OVR visemes' weights per frame (.csv .json)")->group(group);
  app.add_option("--blendshapes", request.blendshapes,
                 "ARKit's mouth and jaw blendshapes per frame (.csv in Live Link Face's layout, .json)")
      ->group(group);
  if (landmarks)
    app.add_option("--landmarks-out", request.landmarks,
                   "The face's points per frame in the video's pixels (*.landmarks.csv)")
        ->group(group);
}

}  // namespace lipmotion::cli
