#include "speaker/report.hpp"

#include <system_error>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/gnuplot.hpp"
#include "core/log.hpp"
#include "dynamics/tasks.hpp"
#include "face/render.hpp"
#include "face/tracker.hpp"
#include "media/audio_decoder.hpp"
#include "media/video_decoder.hpp"
#include "media/video_writer.hpp"
#include "speaker/manifest.hpp"
#include "track/track_io.hpp"

namespace lipmotion::speaker {
namespace fs = std::filesystem;
using Json = nlohmann::json;
namespace {

constexpr int kPreviewSampleRate = 44100;

std::string_view role_name(ClipRole role) { return role == ClipRole::train ? "train" : "held-out"; }

// A CSV field: quoted when it holds a separator, a quote or a line break.
std::string csv_field(const std::string& text) {
  if (text.find_first_of(",\"\n\r") == std::string::npos) return text;
  std::string quoted = "\"";
  for (const char c : text) quoted += c == '"' ? std::string("\"\"") : std::string(1, c);
  return quoted + "\"";
}

std::string clips_csv(const SpeakerBuildReport& report) {
  std::string csv =
      "id,role,seconds,aligned,alignment_score,transcript_fit,frames,lost_frames,face_residual,used,problem\n";
  for (const ClipResult& c : report.clips)
    csv += fmt::format("{},{},{:.3f},{},{:.4f},{},{},{},{:.4f},{},{}\n", csv_field(c.id), role_name(c.role), c.seconds,
                       c.aligned ? "yes" : "no", c.alignment_score,
                       c.transcript_fit ? fmt::format("{:.4f}", *c.transcript_fit) : std::string(), c.frames,
                       c.lost_frames, c.face_residual, c.used ? "yes" : "no", csv_field(c.problem));
  return csv;
}

Json report_json(const SpeakerBuildReport& report) {
  Json clips = Json::array();
  for (const ClipResult& c : report.clips) {
    Json entry{{"id", c.id},
               {"role", role_name(c.role)},
               {"seconds", c.seconds},
               {"aligned", c.aligned},
               {"alignment_score", c.alignment_score},
               {"frames", c.frames},
               {"lost_frames", c.lost_frames},
               {"face_residual", c.face_residual},
               {"used", c.used}};
    if (c.transcript_fit) entry["transcript_fit"] = *c.transcript_fit;
    if (c.blinks) entry["blinks"] = *c.blinks;
    if (!c.problem.empty()) entry["problem"] = c.problem;
    clips.push_back(entry);
  }
  Json held_out = Json::array();
  for (const HeldOutFigures& figures : report.held_out) held_out.push_back(held_out_json(figures));
  const BlinkFigures& b = report.blinks;
  Json blinks{{"learnt", b.learnt},
              {"clips", b.clips},
              {"frames", b.frames},
              {"blinks", b.blinks},
              {"without_eyes", b.without_eyes}};
  if (b.learnt) {
    blinks["rate_per_minute"] = b.rate_per_minute;
    blinks["duration_seconds"] = Json{{"mean", b.duration_mean}, {"sd", b.duration_sd}};
  } else {
    blinks["problem"] = b.problem;
  }
  return Json{{"clips", clips}, {"held_out", held_out}, {"blinks", blinks}};
}

// The blinks' line: what blinks.json holds, or why there is none; and the clips without eyes.
std::string blinks_markdown(const BlinkFigures& b) {
  std::string md = "## Blinks\n\n";
  if (b.learnt)
    md += fmt::format(
        "{} blinks in {} training clips ({} frames with the eyes found): {:.1f} a minute, {:.0f} ± {:.0f} ms at half "
        "closure. `animate` draws them without a background video (blinks.json).\n\n",
        b.blinks, b.clips, b.frames, b.rate_per_minute, 1e3 * b.duration_mean, 1e3 * b.duration_sd);
  else
    md += fmt::format(
        "No blinks.json: {} ({} blinks in {} training clips, {} frames with the eyes found). `animate` keeps the eyes "
        "open; more clips of the speaker give more blinks.\n\n",
        b.problem, b.blinks, b.clips, b.frames);
  if (!b.without_eyes.empty()) {
    md += "Training clips that showed no eyes (left out of the blinks):\n\n";
    for (const std::string& clip : b.without_eyes) md += "- " + clip + "\n";
    md += "\n";
  }
  return md;
}

std::string report_markdown(const SpeakerBuildReport& report, const std::vector<std::string>& pictures,
                            const std::string& picture_problem) {
  std::size_t used = 0, left_out = 0;
  for (const ClipResult& c : report.clips) (c.used ? used : left_out) += 1;
  std::string md = "# Speaker report\n\n";
  md += fmt::format("{} clips: {} used, {} left out or not used (their reason is in the table).\n\n",
                    report.clips.size(), used, left_out);
  md += "## The dynamics on the held-out clips\n\n";
  if (report.held_out.empty()) {
    md += "No held-out clip with a clean face track: nothing measured (give more clips, or `--held-out N`).\n\n";
  } else {
    md +=
        "Each held-out clip's face generated from its phones, against its tracked face. Relative L1 is the L1 error "
        "divided by the clips' own spread (the mean absolute deviation of their parameters from their mean face); "
        "the motion ratios are the RMS velocity and acceleration of the generated face over the tracked one's (1 is "
        "right, below 1 too smooth).\n\n";
    md += "| model | clips | frames | L1 | relative L1 | RMS | velocity ratio | acceleration ratio | correlation |\n";
    md += "|---|---|---|---|---|---|---|---|---|\n";
    for (const HeldOutFigures& f : report.held_out)
      md += fmt::format("| {} | {} | {} | {:.3f} | {:.3f} | {:.3f} | {:.3f} | {:.3f} | {:.3f} |\n", f.model, f.clips,
                        f.frames, f.l1, f.relative_l1, f.rms, f.velocity_ratio, f.acceleration_ratio, f.correlation);
    md += "\n";
  }
  for (const std::string& picture : pictures) md += fmt::format("![{}]({})\n\n", picture, picture);
  if (!picture_problem.empty()) md += fmt::format("(No figure: {}.)\n\n", picture_problem);
  md += blinks_markdown(report.blinks);
  md += "## Clips\n\n";
  md +=
      "Alignment score: the aligner's log-likelihood per frame (its confidence; far below the others is suspect). "
      "Transcript fit: how near the aligner came to refusing the words, as a share of its limit (over 100% is "
      "refused: the sound is explained far better by free phone recognition, over the whole clip or over a "
      "stretch of about a word; a clip near 100% may have a wrong word). "
      "Face residual: the texture the face model could not explain, mean over the fitted frames.\n\n";
  md +=
      "| clip | role | seconds | aligned | alignment score | transcript fit | frames | lost | face residual | used | "
      "problem |\n";
  md += "|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const ClipResult& c : report.clips)
    md += fmt::format("| {} | {} | {:.2f} | {} | {:.2f} | {} | {} | {} | {:.3f} | {} | {} |\n", c.id, role_name(c.role),
                      c.seconds, c.aligned ? "yes" : "no", c.alignment_score,
                      c.transcript_fit ? fmt::format("{:.0f}%", 100.0 * *c.transcript_fit) : std::string(), c.frames,
                      c.lost_frames, c.face_residual, c.used ? "yes" : "no", c.problem);
  return md;
}

// held_out.png: the clip's two leading face parameters over time, tracked and generated.
void write_parameter_figure(const track::Track& tracked, const track::Track& generated, const std::string& id,
                            const fs::path& staging) {
  std::string data;
  for (std::size_t t = 0; t < tracked.frames(); ++t)
    data += fmt::format("{:.4f} {} {} {} {}\n", tracked.fps.frame_time(std::int64_t(t)),
                        tracked.features(Eigen::Index(t), 0), generated.features(Eigen::Index(t), 0),
                        tracked.features(Eigen::Index(t), 1), generated.features(Eigen::Index(t), 1));
  write_text_atomically(staging / "held_out.dat", data);
  const std::string terminal = image_terminal(staging);
  const std::string script = fmt::format(
      "set terminal {} size 900,520\nset output 'held_out.{}'\nset multiplot layout 2,1 title 'held-out clip {}: "
      "tracked and generated face'\nset xlabel 'seconds'\nset ylabel 'y0'\nset key outside right\n"
      "plot 'held_out.dat' using 1:2 with lines lw 2 title 'tracked', '' using 1:3 with lines lw 2 title 'generated'\n"
      "set ylabel 'y1'\nplot 'held_out.dat' using 1:4 with lines lw 2 title 'tracked', '' using 1:5 with lines lw 2 "
      "title 'generated'\nunset multiplot\n",
      terminal, image_extension(terminal), id);
  write_text_atomically(staging / "held_out.gp", script);
  run_gnuplot(staging, {"held_out.gp"});
}

// preview.mp4: the tracked face's render on the left, the generated one's on the right, with the
// clip's sound.
void write_preview(const PreviewClip& clip, const fs::path& face_model, const fs::path& generated_file,
                   const fs::path& staging, const fs::path& output) {
  for (const auto& [track, video] :
       {std::pair{clip.track, staging / "tracked.mp4"}, {generated_file, staging / "generated.mp4"}}) {
    face::RenderRequest request;
    request.track = track;
    request.model = face_model;
    request.output = video;
    request.background = clip.media;
    request.pose = face::pose_path_for(clip.track);
    face::render_to_file(request);
  }
  media::VideoDecoder left(staging / "tracked.mp4"), right(staging / "generated.mp4");
  const int width = left.width(), height = left.height();
  media::VideoWriter writer(staging / "preview.mp4", 2 * width, height, left.frame_rate());
  writer.set_audio(media::decode_audio(clip.media, kPreviewSampleRate).samples, kPreviewSampleRate);
  media::VideoFrame a, b;
  std::vector<std::uint8_t> both(std::size_t(2 * width) * std::size_t(height) * 3);
  while (left.next_frame(a) && right.next_frame(b)) {
    for (int y = 0; y < height; ++y) {
      std::copy_n(a.pixel(0, y), std::size_t(width) * 3, both.data() + std::size_t(y) * std::size_t(2 * width) * 3);
      std::copy_n(b.pixel(0, y), std::size_t(width) * 3,
                  both.data() + (std::size_t(y) * std::size_t(2 * width) + std::size_t(width)) * 3);
    }
    writer.write_frame(both.data(), std::ptrdiff_t(2 * width) * 3);
  }
  writer.finish();
  fs::rename(staging / "preview.mp4", output);
}

}  // namespace

void write_report(const SpeakerBuildReport& report, const ReportInputs& inputs) {
  ensure_directory(inputs.dir);
  std::vector<std::string> pictures;
  std::string picture_problem;
  if (inputs.preview) {
    const StagingFolder staging(inputs.dir);
    const fs::path model_file =
        inputs.face_model.parent_path() / (std::string(dynamics::kind_name(inputs.models.front())) + ".json");
    // The held-out clip's phones generated again by the speaker's default dynamics model, as
    // `lipmotion generate --track` does.
    dynamics::GenerateOptions generate;
    generate.model = model_file;
    generate.track = inputs.preview->track;
    generate.output = staging.path() / "generated.track.csv";
    dynamics::generate_track(generate);
    const fs::path& generated_file = generate.output;
    const track::Track generated = track::read_track(generated_file);
    try {
      write_parameter_figure(track::read_track(inputs.preview->track), generated, inputs.preview->id, staging.path());
      for (const std::string picture : {"held_out.png", "held_out.svg"})
        if (fs::exists(staging.path() / picture)) {
          fs::rename(staging.path() / picture, inputs.dir / picture);
          pictures.push_back(picture);
        }
    } catch (const Error& e) {
      picture_problem = e.what();
      warn("speaker report: no figure ({})", picture_problem);
    }
    if (inputs.write_preview)
      write_preview(*inputs.preview, inputs.face_model, generated_file, staging.path(), inputs.dir / "preview.mp4");
  } else {
    picture_problem = "no held-out clip with a clean track";
  }
  write_text_atomically(inputs.dir / "clips.csv", clips_csv(report));
  write_text_atomically(inputs.dir / "report.json", report_json(report).dump(2) + "\n");
  write_text_atomically(inputs.dir / "report.md", report_markdown(report, pictures, picture_problem));
}

}  // namespace lipmotion::speaker
