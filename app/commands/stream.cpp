// lipmotion stream --model M --fps F: timed phone labels on stdin, face features on stdout as
// soon as each frame is determined (docs/DYNAMICS.md, "Streaming").
#include <iostream>
#include <memory>
#include <string>

#include "command.hpp"
#include "core/frame_rate.hpp"
#include "dynamics/tasks.hpp"
#include "export_options.hpp"
#include "generation_option.hpp"
#include "max_duration_option.hpp"
#include "speaker_option.hpp"

namespace lipmotion::cli {
namespace {

Runner setup(CLI::App& app) {
  auto options = std::make_shared<dynamics::StreamOptions>();
  auto fps = std::make_shared<std::string>();
  auto lookahead = std::make_shared<std::size_t>(25);
  app.footer(
      "Input, one phone a line, in time order: START END PHONE (seconds), e.g. '0.00 0.32 SIL'; blank lines and\n"
      "lines starting with # are skipped. Output: a track (docs/FORMATS.md, \"Tracks\": '# fps=F', header, one\n"
      "row per frame), each row written and flushed once its frame is determined: when a label reaches the\n"
      "frame's end (voting as in docs/FORMATS.md). dpds, slds, hmm and arhmm then emit the frame at once, in O(d)\n"
      "memory; brand needs lookahead (--lookahead frames, default 25 = 1 s at 25 fps) because its trajectory\n"
      "depends on later phones.");
  auto models = ModelOptions::add_to(app);
  models->add(app, "--model", options->model, SpeakerModel::dynamics,
              "Dynamics model: a file from lipmotion train, or a kind (dpds, slds …) of the speaker's");
  app.add_option("--fps", *fps, "Output frame rate (25, 30000/1001, 29.97 …)")->required();
  add_generation_option(app, options->generation);
  auto* lookahead_option =
      app.add_option("--lookahead", *lookahead, "brand: frames of lookahead before a frame is emitted");
  auto exports = std::make_shared<exports::ExportRequest>();
  auto aam = std::make_shared<std::filesystem::path>();
  add_export_options(app, *exports, aam.get());
  add_max_duration_option(app, options->max_duration);
  return [=]() {
    models->resolve();
    options->fps = FrameRate::parse(*fps);
    if (lookahead_option->count() > 0) options->lookahead = *lookahead;
    std::ios::sync_with_stdio(false);
    // The exports are written when the input ends (docs/EXPORTS.md); the frames go out as they come.
    exports::ExportSession exported(*exports, *aam, models->speaker(), {options->model});
    exports::FrameRecorder recorder(options->fps);
    if (exported.active())
      options->on_frame = [&recorder](phonetics::PhoneId phone, const Eigen::VectorXd& frame) {
        recorder.add(phone, frame);
      };
    dynamics::stream_track(*options, std::cin, std::cout);
    const double end = options->fps.frame_time(static_cast<std::int64_t>(recorder.frames()));
    exported.write_generated(recorder.take(), end, {});
  };
}

const bool registered = register_command("stream", setup);

}  // namespace
}  // namespace lipmotion::cli
