#include "speaker/build.hpp"

#include <algorithm>
#include <atomic>
#include <bit>
#include <chrono>
#include <cmath>
#include <map>
#include <mutex>
#include <set>
#include <system_error>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "align/corpus.hpp"
#include "align/tasks.hpp"
#include "audio/video_frame_features.hpp"
#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "core/parallel.hpp"
#include "core/speaker_locator.hpp"
#include "core/text.hpp"
#include "dynamics/tasks.hpp"
#include "eval/metrics.hpp"
#include "export/face_geometry.hpp"
#include "export/mouth_calibration.hpp"
#include "face/aam_build.hpp"
#include "face/annotate.hpp"
#include "face/blink_model.hpp"
#include "face/dlib_landmarks.hpp"
#include "face/head_motion.hpp"
#include "face/tracker.hpp"
#include "media/audio_decoder.hpp"
#include "media/checksum.hpp"
#include "phonetics/label_io.hpp"
#include "speaker/eye_cache.hpp"
#include "speaker/landmark_cache.hpp"
#include "speaker/manifest.hpp"
#include "speaker/report.hpp"
#include "speaker/segments.hpp"
#include "speaker/work_cache.hpp"
#include "synth/speech.hpp"
#include "track/track_io.hpp"

namespace lipmotion::speaker {
namespace fs = std::filesystem;
using Json = nlohmann::json;
namespace {

using Clock = std::chrono::steady_clock;

// The clips as the passes see them: the result so far, with what later passes need.
struct Clip {
  ClipResult result;
  std::string media_sha, transcript_sha;
  fs::path alignment, track;  // in the work folder, once made
  FrameRate fps;              // the track's, once made
  bool readable = false;      // its audio decoded
};

// Words no lexicon has: eSpeak NG's pronunciation, with a warning (as `align` does).
phonetics::Pronunciation guess_with_espeak(std::string_view word) { return synth::guess_pronunciation(word); }

// A clip the passes can work on: its audio decodes and it has a transcript.
bool usable_clip(const Clip& clip) { return clip.readable && !clip.result.transcript.empty(); }

std::string_view role_name(ClipRole role) { return role == ClipRole::train ? "train" : "held-out"; }

// `count` indices spread evenly over [0, n): the held-out clips, the same for the same clips.
std::set<std::size_t> spread_indices(std::size_t n, std::size_t count) {
  std::set<std::size_t> chosen;
  for (std::size_t k = 0; k < count; ++k) chosen.insert(std::min(n - 1, (2 * k + 1) * n / (2 * count)));
  return chosen;
}

// A word for a POSIX shell, in single quotes.
std::string shell_quoted(const std::string& word) {
  std::string quoted = "'";
  for (const char c : word) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return quoted + "'";
}

std::size_t held_out_count(const SpeakerBuildOptions& options, std::size_t clips) {
  if (options.held_out) return *options.held_out;
  if (clips < 5) return 0;
  return std::clamp<std::size_t>((clips + 5) / 10, 1, 20);
}

class Builder {
 public:
  explicit Builder(const SpeakerBuildOptions& options)
      : options_(options), out_(options.output), work_(options.work_dir()) {}

  SpeakerBuildReport build() {
    ensure_directory(out_);
    prepare();
    timed("align", [&] { return align_clips(nullptr); });
    timed("track", [&] { return track_clips(nullptr); });
    timed("dynamics", [&] { return train_dynamics(); });
    timed("face extras", [&] { return learn_face_extras(); });
    timed("blinks", [&] { return learn_blinks(); });
    timed("measure", [&] { return measure(); });
    timed("install", [&] { return install(); });
    report_.speaker_dir = out_;
    for (const Clip& clip : clips_) report_.clips.push_back(clip.result);
    timed("report", [&] {
      write_report(report_, ReportInputs{out_ / "report", out_ / "face.aam", options_.models, preview_inputs(),
                                         options_.preview});
      return false;
    });
    write_manifest(out_, manifest_inputs());
    return report_;
  }

  // The joint passes before the per-clip work.
  void prepare() {
    ensure_directory(work_);
    timed("collect", [&] { return collect(); });
    timed("aligner", [&] { return train_aligner(); });
    timed("annotate", [&] { return annotate(); });
    timed("face", [&] { return build_face_model(); });
  }

  const std::vector<Clip>& clips() const { return clips_; }

  // A plan's per-clip passes for one clip, the joint models already in the work folder.
  void build_one(const std::string& id) {
    read_clips();
    const auto it = std::find_if(clips_.begin(), clips_.end(), [&](const Clip& c) { return c.result.id == id; });
    if (it == clips_.end()) throw UsageError(fmt::format("the plan has no clip '{}'", id), work_ / "clips.json");
    if (!usable_clip(*it)) return;
    aligner_sha_ = media::sha256_of_file(work_ / "aligner.hmm");
    face_sha_ = media::sha256_of_file(work_ / "face.aam");
    align_clips(&id);
    track_clips(&id);
    if (it->result.role == ClipRole::train) observe_eyes(&id, nullptr);
  }

 private:
  // Runs a pass, saying (with --verbose) how long it took; `pass` returns whether it reused the
  // cache for all its work.
  template <typename Pass>
  void timed(const std::string& stage, Pass pass) {
    const auto start = Clock::now();
    const bool reused = pass();
    info("speaker build: {} {} in {:.1f} s", stage, reused ? "reused" : "done",
         std::chrono::duration<double>(Clock::now() - start).count());
  }

  Json version_key() const { return Json{{"lipmotion", LIPMOTION_VERSION}}; }

  // ---- collect: the clips, their transcripts, checksums and roles.
  bool collect() {
    const std::vector<fs::path> media = face::expand_media_paths(options_.inputs);
    align::CorpusOptions corpus;
    corpus.roots = options_.inputs;
    corpus.transcripts = options_.transcripts;
    // Listed, not found: a long recording has its subtitles instead, and a clip without any
    // transcript is reported in the report card, not warned about here.
    std::map<std::string, align::CorpusEntry> transcribed;
    for (align::CorpusEntry& entry : align::list_corpus(corpus))
      if (!entry.transcript.empty()) transcribed.emplace(entry.id, entry);
    for (const fs::path& file : media) {
      Clip clip;
      clip.result.id = file.stem().string();
      clip.result.media = file;
      if (const auto it = transcribed.find(clip.result.id); it != transcribed.end()) {
        clip.result.transcript = it->second.transcript;
      } else if (const fs::path subtitles = subtitles_of(file); !subtitles.empty()) {
        for (const Segment& segment : cut_recording(file, subtitles)) {
          Clip part;
          part.result.id = segment.id;
          part.result.media = segment.media;
          part.result.transcript = segment.transcript;
          clips_.push_back(std::move(part));
        }
        continue;
      } else {
        clip.result.problem =
            "no transcript (ID.txt, .align, .json, .TextGrid, or .srt/.vtt subtitles) beside it or in --transcripts";
      }
      clips_.push_back(std::move(clip));
    }
    std::sort(clips_.begin(), clips_.end(), [](const Clip& a, const Clip& b) { return a.result.id < b.result.id; });
    for (std::size_t i = 1; i < clips_.size(); ++i)
      if (clips_[i].result.id == clips_[i - 1].result.id)
        throw UsageError(fmt::format("two media files have the same name '{}' ({} and {}): give each clip its own name",
                                     clips_[i].result.id, clips_[i - 1].result.media.string(),
                                     clips_[i].result.media.string()));
    ensure_directory(work_ / "clips");
    Progress progress("reading clips", clips_.size());
    parallel_for(clips_.size(), [&](std::size_t i) {
      Clip& clip = clips_[i];
      if (clip.result.transcript.empty()) {  // left out already: not worth reading
        progress.advance();
        return;
      }
      try {
        read_clip(clip);
      } catch (const std::exception& e) {
        clip.result.problem = "cannot read it: " + describe(e);
      }
      progress.advance();
    });
    std::vector<std::size_t> usable;
    for (std::size_t i = 0; i < clips_.size(); ++i)
      if (usable_clip(clips_[i])) usable.push_back(i);
    if (usable.empty()) throw Error("no usable clip: every media file lacks a transcript or cannot be read", out_);
    if (!options_.held_out_list.empty()) {
      hold_out_listed(usable);
    } else {
      const std::size_t held_out = held_out_count(options_, usable.size());
      if (held_out >= usable.size())
        throw UsageError(
            fmt::format("--held-out {} leaves no clip to train on ({} usable clips)", held_out, usable.size()));
      for (const std::size_t k : spread_indices(usable.size(), held_out))
        clips_[usable[k]].result.role = ClipRole::held_out;
    }
    write_clips();
    return false;
  }

  // A clip's checksums and duration, from work/clips/ID.json when its files have the same size
  // and modification time as when they were read (as make judges files), else by reading them.
  void read_clip(Clip& clip) const {
    const auto stamp = [](const fs::path& file) {
      return Json{{"path", file.string()},
                  {"bytes", fs::file_size(file)},
                  {"modified", fs::last_write_time(file).time_since_epoch().count()}};
    };
    const fs::path dir = work_ / "clips";
    const fs::path file = dir / (clip.result.id + ".json");
    const Json key{
        {"pass", "read"}, {"media", stamp(clip.result.media)}, {"transcript", stamp(clip.result.transcript)}};
    if (is_fresh(file, key)) {
      try {
        const Json read = Json::parse(read_file(file));
        clip.media_sha = read.at("media_sha256").get<std::string>();
        clip.transcript_sha = read.at("transcript_sha256").get<std::string>();
        clip.result.seconds = read.at("seconds").get<double>();
        clip.readable = true;
        return;
      } catch (const nlohmann::json::exception&) {
        // A damaged cache entry: read the clip again.
      }
    }
    clip.media_sha = media::sha256_of_file(clip.result.media);
    clip.transcript_sha = media::sha256_of_file(clip.result.transcript);
    clip.result.seconds = media::decode_audio(clip.result.media).duration();
    clip.readable = true;
    write_text_atomically(file, Json{{"media_sha256", clip.media_sha},
                                     {"transcript_sha256", clip.transcript_sha},
                                     {"seconds", clip.result.seconds}}
                                        .dump(1) +
                                    "\n");
    record_key(file, key);
  }

  // The clips as a corpus for the aligner's tasks: the recordings' folders (and the segments') with
  // a split file in the work folder that selects these clips, as role `role`.
  align::CorpusOptions corpus_of(const std::vector<const Clip*>& clips, const std::string& role) const {
    align::CorpusOptions corpus;
    corpus.roots = options_.inputs;
    std::error_code error;
    if (fs::is_directory(work_ / "segments", error)) corpus.roots.push_back(work_ / "segments");
    corpus.transcripts = options_.transcripts;
    std::string lines;
    for (const Clip* clip : clips) lines += clip->result.id + "\t" + role + "\n";
    corpus.split = work_ / (role + ".split.tsv");
    write_text_atomically(corpus.split, lines);
    corpus.role = role;
    return corpus;
  }

  // --held-out-list: the clips it names are held out.
  void hold_out_listed(const std::vector<std::size_t>& usable) {
    const std::string list = read_file(options_.held_out_list);
    for (const std::string_view line : split(list, '\n')) {
      const std::string id(trim(line));
      if (id.empty() || id.front() == '#') continue;
      const auto it = std::find_if(clips_.begin(), clips_.end(), [&](const Clip& c) { return c.result.id == id; });
      if (it == clips_.end())
        throw UsageError(fmt::format("no clip '{}' among the recordings", id.substr(0, 60)), options_.held_out_list);
      it->result.role = ClipRole::held_out;
    }
    const auto usable_held_out = std::count_if(
        usable.begin(), usable.end(), [&](std::size_t i) { return clips_[i].result.role == ClipRole::held_out; });
    if (std::size_t(usable_held_out) >= usable.size())
      throw UsageError(fmt::format("it holds out all {} usable clips: none is left to train on", usable.size()),
                       options_.held_out_list);
  }

  // ID.srt or ID.vtt beside the recording or in --transcripts, or empty.
  fs::path subtitles_of(const fs::path& media) const {
    std::error_code error;
    for (const fs::path& dir : {media.parent_path(), options_.transcripts}) {
      if (dir.empty()) continue;
      for (const char* ext : {".srt", ".vtt"})
        if (const fs::path file = dir / (media.stem().string() + ext); fs::is_regular_file(file, error)) return file;
    }
    return {};
  }

  // A long recording cut at its subtitles' cues into work/segments/ID/, once for the same files.
  std::vector<Segment> cut_recording(const fs::path& media, const fs::path& subtitles) const {
    const fs::path dir = work_ / "segments" / media.stem().string();
    const fs::path list = dir / "segments.json";
    const Json key{
        {"pass", "segments"}, {"media", media::sha256_of_file(media)}, {"subtitles", media::sha256_of_file(subtitles)}};
    std::vector<Segment> segments;
    if (is_fresh(list, key)) {
      for (const Json& entry : Json::parse(read_file(list)))
        segments.push_back({entry.at("id").get<std::string>(), dir / entry.at("media").get<std::string>(),
                            dir / entry.at("transcript").get<std::string>()});
      return segments;
    }
    std::error_code ignored;
    fs::remove_all(dir, ignored);
    segments = cut_at_cues(media, read_subtitles(subtitles), dir);
    Json entries = Json::array();
    for (const Segment& segment : segments)
      entries.push_back(Json{{"id", segment.id},
                             {"media", segment.media.filename().string()},
                             {"transcript", segment.transcript.filename().string()}});
    write_text_atomically(list, entries.dump(1) + "\n");
    record_key(list, key);
    return segments;
  }

  // clips.json: what collect found, for the per-clip jobs of a plan.
  void write_clips() const {
    Json list = Json::array();
    for (const Clip& clip : clips_)
      list.push_back(Json{{"id", clip.result.id},
                          {"media", clip.result.media.string()},
                          {"transcript", clip.result.transcript.string()},
                          {"media_sha256", clip.media_sha},
                          {"transcript_sha256", clip.transcript_sha},
                          {"seconds", clip.result.seconds},
                          {"readable", clip.readable},
                          {"role", role_name(clip.result.role)},
                          {"problem", clip.result.problem}});
    write_text_atomically(work_ / "clips.json", list.dump(1) + "\n");
  }

  void read_clips() {
    const fs::path file = work_ / "clips.json";
    Json list;
    try {
      list = Json::parse(read_file(file));
      for (const Json& entry : list) {
        Clip clip;
        clip.result.id = entry.at("id").get<std::string>();
        clip.result.media = entry.at("media").get<std::string>();
        clip.result.transcript = entry.at("transcript").get<std::string>();
        clip.media_sha = entry.at("media_sha256").get<std::string>();
        clip.transcript_sha = entry.at("transcript_sha256").get<std::string>();
        clip.result.seconds = entry.at("seconds").get<double>();
        clip.readable = entry.at("readable").get<bool>();
        clip.result.role = entry.at("role").get<std::string>() == "train" ? ClipRole::train : ClipRole::held_out;
        clip.result.problem = entry.at("problem").get<std::string>();
        clips_.push_back(std::move(clip));
      }
    } catch (const nlohmann::json::exception& e) {
      throw Error(fmt::format("not a plan's clip list ({})", e.what()), file);
    }
  }

  Json clip_key(const Clip& clip) const {
    return Json{{"id", clip.result.id}, {"media", clip.media_sha}, {"transcript", clip.transcript_sha}};
  }

  std::vector<const Clip*> training_clips() const {
    std::vector<const Clip*> chosen;
    for (const Clip& clip : clips_)
      if (usable_clip(clip) && clip.result.role == ClipRole::train) chosen.push_back(&clip);
    return chosen;
  }

  // ---- aligner: trained on the training clips' transcripts.
  bool train_aligner() {
    const fs::path model = work_ / "aligner.hmm";
    const fs::path prior = options_.adapt
                               ? (options_.aligner_prior.empty()
                                      ? speaker_model_file(find_shipped_speaker(), SpeakerModel::adaptation_prior)
                                      : options_.aligner_prior)
                               : fs::path();
    Json key = version_key();
    key["pass"] = "aligner";
    key["aligner_algorithm"] = align::kAlignerAlgorithmVersion;
    key["prior"] = prior.empty() ? std::string() : media::sha256_of_file(prior);
    if (!options_.aligner_config.empty()) key["config"] = media::sha256_of_file(options_.aligner_config);
    if (!options_.short_pause) key["short_pause"] = false;
    for (const Clip* clip : training_clips()) key["clips"].push_back(clip_key(*clip));
    if (is_fresh(model, key)) {
      aligner_sha_ = media::sha256_of_file(model);
      return true;
    }
    align::AlignerTrainTask task;
    task.corpus = corpus_of(training_clips(), "train");
    task.pronunciation.guess = guess_with_espeak;
    task.adapt_from = prior;
    task.feature_config = options_.aligner_config;
    task.training.graph.short_pause_between_words = options_.short_pause;
    task.output = model;
    align::train_aligner(task);
    record_key(model, key);
    aligner_sha_ = media::sha256_of_file(model);
    return false;
  }

  // ---- align: every usable clip (or only `only`), with the speaker's aligner.
  bool align_clips(const std::string* only) {
    const fs::path dir = work_ / "alignments";
    ensure_directory(dir);
    std::vector<Clip*> stale;
    std::map<std::string, Json> keys;
    for (Clip& clip : clips_) {
      if (!usable_clip(clip) || (only != nullptr && clip.result.id != *only)) continue;
      clip.alignment = dir / (clip.result.id + ".json");
      Json key = clip_key(clip);
      key["aligner"] = aligner_sha_;
      key["aligner_algorithm"] = align::kAlignerAlgorithmVersion;
      if (!is_fresh(clip.alignment, key)) stale.push_back(&clip);
      keys[clip.result.id] = key;
    }
    if (!stale.empty()) {
      align::AlignCorpusTask task;
      task.corpus = corpus_of(std::vector<const Clip*>(stale.begin(), stale.end()),
                              only != nullptr ? "align-" + *only : std::string("align"));
      task.pronunciation.guess = guess_with_espeak;
      task.model = work_ / "aligner.hmm";
      task.output_dir = dir;
      const align::CorpusAlignmentSummary summary = align::align_corpus(task);
      std::map<std::string, std::string> failures;
      for (const align::ClipFailure& failure : summary.failures) failures[failure.id] = failure.cause;
      for (Clip* clip : stale) {
        if (const auto it = failures.find(clip->result.id); it != failures.end()) {
          clip->result.problem = "not aligned: " + it->second;
          std::error_code ignored;
          fs::remove(clip->alignment, ignored);
        } else {
          record_key(clip->alignment, keys[clip->result.id]);
        }
      }
    }
    for (Clip& clip : clips_) {
      if (!keys.contains(clip.result.id) || !is_fresh(clip.alignment, keys[clip.result.id])) continue;
      const phonetics::Alignment alignment = phonetics::read_alignment(clip.alignment);
      clip.result.aligned = true;
      clip.result.alignment_score = alignment.score.value_or(0.0);
      if (alignment.transcript_fit) clip.result.transcript_fit = alignment.transcript_fit->share_of_limit();
    }
    return stale.empty();
  }

  // ---- annotate: dlib's landmarks on a sample of the training clips' frames, written to a staging
  // folder first so that a killed pass leaves no half sample behind. Each clip's landmarks are
  // kept (work/landmarks/), so that a build given more clips runs the predictor on those only.
  bool annotate() {
    annotations_ = work_ / "annotations";
    face::AnnotateOptions annotate;
    annotate.frames = options_.annotate_frames;
    std::vector<const Clip*> clips = training_clips();
    std::vector<fs::path> media;
    for (const Clip* clip : clips) media.push_back(clip->result.media);
    // A power of two: adding clips seldom changes it, and so seldom the landmarks they need.
    annotate.sample_every =
        static_cast<int>(std::bit_floor(static_cast<unsigned>(face::annotation_step(media, annotate))));
    Json key = version_key();
    key["pass"] = "annotate";
    key["frames"] = options_.annotate_frames;
    key["step"] = annotate.sample_every;
    for (const Clip* clip : clips) key["clips"].push_back(clip->media_sha);
    const fs::path done = annotations_ / "sample.done";
    annotations_key_ = key;
    if (is_fresh(done, key)) return true;
    const std::vector<ClipLandmarks> landmarks = clip_landmarks(clips, annotate);
    const fs::path staging = work_ / "annotations.partial";
    std::error_code ignored;
    fs::remove_all(staging, ignored);
    const face::AnnotateReport report =
        face::annotate_from_landmarks(media, landmarks, annotate.sample_every, staging, annotate);
    write_text_atomically(staging / "sample.done", report.summary() + "\n");
    fs::remove_all(annotations_, ignored);
    fs::rename(staging, annotations_);
    record_key(done, key);
    return false;
  }

  // Each clip's annotation landmarks, from work/landmarks/ID.landmarks when made with the same
  // clip and options, else from dlib's predictor (a predictor per thread).
  std::vector<ClipLandmarks> clip_landmarks(const std::vector<const Clip*>& clips,
                                            const face::AnnotateOptions& annotate) {
    const fs::path dir = work_ / "landmarks";
    ensure_directory(dir);
    std::vector<ClipLandmarks> landmarks(clips.size());
    std::vector<std::size_t> stale;
    std::vector<Json> keys(clips.size());
    for (std::size_t i = 0; i < clips.size(); ++i) {
      const fs::path file = dir / (clips[i]->result.id + ".landmarks");
      keys[i] = version_key();
      keys[i]["pass"] = "landmarks";
      keys[i]["media"] = clips[i]->media_sha;
      keys[i]["step"] = annotate.sample_every;
      keys[i]["detect_every"] = annotate.detect_every;
      keys[i]["detect_size"] = annotate.detect_size;
      if (is_fresh(file, keys[i]))
        landmarks[i] = read_landmarks(file);
      else
        stale.push_back(i);
    }
    if (stale.empty()) return landmarks;
    require_readable_file(annotate.predictor);
    face::for_each_with_landmarker(stale.size(), "annotating", annotate.predictor, annotate.detect_size,
                                   [&](std::size_t k, face::DlibLandmarker& landmarker) {
                                     const std::size_t i = stale[k];
                                     const fs::path file = dir / (clips[i]->result.id + ".landmarks");
                                     landmarks[i] = face::annotation_landmarks(clips[i]->result.media, landmarker,
                                                                               annotate, annotate.sample_every);
                                     write_landmarks(file, landmarks[i]);
                                     record_key(file, keys[i]);
                                   });
    return landmarks;
  }

  // ---- face: the AAM from the sample.
  bool build_face_model() {
    const fs::path model = work_ / "face.aam";
    Json key = annotations_key_;
    key["pass"] = "face";
    const face::AamBuildOptions build;
    key["points"] = build.points;
    key["params"] = build.params;
    const bool reused = is_fresh(model, key);
    if (!reused) {
      face::build_aam_file({annotations_}, model, build);
      record_key(model, key);
    }
    face_sha_ = media::sha256_of_file(model);
    return reused;
  }

  // ---- track: every aligned clip (or only `only`), labelled with its phones; a tracker per thread.
  bool track_clips(const std::string* only) {
    const fs::path dir = work_ / "tracks";
    ensure_directory(dir);
    std::vector<Clip*> aligned, stale;
    std::map<std::string, Json> keys;
    for (Clip& clip : clips_) {
      if (!clip.result.aligned || (only != nullptr && clip.result.id != *only)) continue;
      clip.track = dir / (clip.result.id + ".track.csv");
      Json key = clip_key(clip);
      key["alignment"] = media::sha256_of_file(clip.alignment);
      key["face"] = face_sha_;
      if (!is_fresh(clip.track, key)) stale.push_back(&clip);
      keys[clip.result.id] = key;
      aligned.push_back(&clip);
    }
    if (!stale.empty()) {
      const face::AamModel model = face::AamModel::load(work_ / "face.aam");
      const face::TrackOptions track_options;
      const unsigned threads = std::max(1u, std::min<unsigned>(default_thread_count(), unsigned(stale.size())));
      std::atomic<std::size_t> next{0};
      Progress progress("tracking", stale.size());
      parallel_for(
          threads,
          [&](std::size_t) {
            face::FaceTracker tracker(model, track_options);
            for (std::size_t i = next++; i < stale.size(); i = next++) {
              Clip& clip = *stale[i];
              try {
                const phonetics::Alignment alignment = phonetics::read_alignment(clip.alignment);
                face::FaceTrack result = tracker.track(clip.result.media, &alignment);
                face::TrackFilesRequest request;
                request.video = clip.result.media;
                request.model = work_ / "face.aam";
                request.output = clip.track;
                face::write_track_files(result, request, model);
                record_key(clip.track, keys[clip.result.id]);
              } catch (const std::exception& e) {
                clip.result.problem = "not tracked: " + describe(e);
              }
              progress.advance();
            }
          },
          threads);
    }
    for (Clip* clip : aligned) {
      if (!is_fresh(clip->track, keys[clip->result.id])) continue;
      summarise_track(*clip);
    }
    return stale.empty();
  }

  static void summarise_track(Clip& clip) {
    const track::Track track = track::read_track(clip.track);
    clip.fps = track.fps;
    clip.result.frames = track.frames();
    if (const std::string* lost = track.find_metadata("lost_frames")) clip.result.lost_frames = std::stoul(*lost);
    const std::vector<face::FramePose> poses = face::read_poses(face::pose_path_for(clip.track));
    double residual = 0;
    std::size_t found = 0;
    for (const face::FramePose& pose : poses)
      if (pose.found) {
        residual += pose.residual;
        ++found;
      }
    clip.result.face_residual = found ? residual / double(found) : 0.0;
    if (found == 0)
      clip.result.problem = "no face found in any frame";
    else if (clip.result.lost_frames > 0)
      clip.result.problem = fmt::format("face lost in {} of {} frames: not used for the dynamics",
                                        clip.result.lost_frames, clip.result.frames);
  }

  // Tracks fit for training or measuring: the face never lost, at the speaker's frame rate (that
  // of most clips).
  std::vector<Clip*> clean_tracks(ClipRole role) {
    std::map<std::string, std::size_t> rates;
    for (Clip& clip : clips_)
      if (!clip.track.empty() && clip.result.frames > 0) ++rates[clip.fps.to_string()];
    std::string speaker_rate;
    std::size_t most = 0;
    for (const auto& [rate, count] : rates)
      if (count > most) std::tie(speaker_rate, most) = std::tie(rate, count);
    std::vector<Clip*> chosen;
    for (Clip& clip : clips_) {
      if (clip.track.empty() || clip.result.frames == 0 || clip.result.lost_frames > 0 || clip.result.role != role)
        continue;
      if (const std::string rate = clip.fps.to_string(); rate != speaker_rate) {
        clip.result.problem = fmt::format("{} fps where the speaker's clips have {} fps: not used", rate, speaker_rate);
        continue;
      }
      chosen.push_back(&clip);
    }
    return chosen;
  }

  // ---- dynamics: every model kind asked for, on the clean training tracks, each with its audio
  // conditioning learnt from their recordings.
  bool train_dynamics() {
    const std::vector<Clip*> train = clean_tracks(ClipRole::train);
    if (train.empty()) throw Error("no training clip has a clean face track: the report's clips say why", work_);
    bool reused = true;
    Json tracks = Json::array();
    std::map<fs::path, fs::path> media_of_track;
    for (Clip* clip : train) {
      clip->result.used = true;
      tracks.push_back(media::sha256_of_file(clip->track));
      media_of_track[clip->track] = clip->result.media;
    }
    // Each recording's audio features, taken once for all the kinds that retrain.
    auto features = std::make_shared<std::map<fs::path, FeatureMatrix>>();
    const dynamics::TrackAudio recordings{std::string(audio::kVideoFrameFeaturesName),
                                     [media_of_track, features](const fs::path& file, const track::Track& track) {
                                       auto [it, added] = features->try_emplace(file);
                                       if (added)
                                         it->second = audio::video_frame_features(media_of_track.at(file), track.fps,
                                                                                  track.frames());
                                       return it->second;
                                     }};
    for (const dynamics::ModelKind kind : options_.models) {
      const fs::path model = work_ / (std::string(dynamics::kind_name(kind)) + ".json");
      Json key = version_key();
      key["pass"] = "dynamics";
      key["kind"] = dynamics::kind_name(kind);
      key["tracks"] = tracks;
      dynamics::TrainOptions train_options;
      train_options.kind = kind;
      // What decides the model beside its tracks: a change to either retrains it.
      key["fit"] = train_options.fit.to_json();
      key["training_algorithm"] = dynamics::kTrainingAlgorithmVersion;
      key["audio_conditioning"] = {{"version", dynamics::kAudioConditioningVersion},
                                   {"features", audio::kVideoFrameFeaturesName}};
      if (is_fresh(model, key)) continue;
      reused = false;
      for (const Clip* clip : train) train_options.inputs.push_back(clip->track);
      train_options.audio = recordings;
      train_options.output = model;
      dynamics::train_model(train_options);
      record_key(model, key);
    }
    return reused;
  }

  // ---- face extras: what the face model needs beside it, from the clean training tracks: the
  // mouth calibration the exports scale by, and the head motion animate draws without a video.
  bool learn_face_extras() {
    const std::vector<Clip*> train = clean_tracks(ClipRole::train);
    Json key = version_key();
    key["face"] = face_sha_;
    key["tracks"] = Json::array();
    for (const Clip* clip : train) key["tracks"].push_back(media::sha256_of_file(clip->track));
    bool reused = true;
    const fs::path calibration = exports::calibration_file_for(work_ / "face.aam");
    Json calibration_key = key;
    calibration_key["pass"] = "mouth calibration";
    calibration_key["calibration_version"] = exports::kMouthCalibrationVersion;
    if (!is_fresh(calibration, calibration_key)) {
      reused = false;
      std::vector<track::Track> tracks;
      for (const Clip* clip : train) tracks.push_back(track::read_track(clip->track));
      exports::calibrate_mouth(exports::FaceGeometry(face::AamModel::load(work_ / "face.aam")), tracks)
          .save(calibration);
      record_key(calibration, calibration_key);
    }
    const fs::path head_motion = face::head_motion_path_for(work_ / "face.aam");
    key["pass"] = "head motion";
    if (!is_fresh(head_motion, key)) {
      reused = false;
      std::vector<std::vector<face::FramePose>> poses;
      for (const Clip* clip : train) poses.push_back(face::read_poses(face::pose_path_for(clip->track)));
      try {
        face::HeadMotionModel::learn(poses, train.front()->fps).save(head_motion);
        record_key(head_motion, key);
      } catch (const Error& e) {
        // Too few steady frames for a head-motion model: animate then keeps the head still.
        warn("speaker build: no head motion: {}", describe(e));
        std::error_code ignored;
        fs::remove(head_motion, ignored);
      }
    }
    return reused;
  }

  // ---- blinks, per clip: each training clip's eyes (or only `only`'s), dlib over every frame;
  // the first worker's landmarker `loaded` when given. A clip that cannot be read is told in the
  // report and left out. Whether every clip's eyes were already there.
  bool observe_eyes(const std::string* only, face::DlibLandmarker* loaded) {
    const fs::path dir = work_ / "eyes";
    ensure_directory(dir);
    std::vector<const Clip*> stale;
    for (const Clip* clip : training_clips())
      if ((only == nullptr || clip->result.id == *only) && !is_fresh(eyes_file(*clip), eyes_key(*clip)))
        stale.push_back(clip);
    if (stale.empty()) return true;
    require_readable_file(face::default_shape_predictor_path());
    std::mutex problems;
    face::for_each_with_landmarker(
        stale.size(), "finding blinks", face::default_shape_predictor_path(), face::kDefaultDetectSize,
        [&](std::size_t k, face::DlibLandmarker& landmarker) {
          const Clip& clip = *stale[k];
          try {
            write_eyes(eyes_file(clip),
                       face::observe_eyes(clip.result.media, landmarker, face::kDefaultEyesDetectEvery));
            record_key(eyes_file(clip), eyes_key(clip));
          } catch (const std::exception& e) {
            const std::lock_guard lock(problems);
            eyes_problems_[clip.result.id] = describe(e);
          }
        },
        loaded);
    return false;
  }

  fs::path eyes_file(const Clip& clip) const { return work_ / "eyes" / (clip.result.id + ".eyes.json"); }

  Json eyes_key(const Clip& clip) const {
    Json key = version_key();
    key["pass"] = "eyes";
    key["media"] = clip.media_sha;
    key["eyes_algorithm"] = face::kEyesAlgorithmVersion;
    key["detect_every"] = face::kDefaultEyesDetectEvery;
    key["detect_size"] = face::kDefaultDetectSize;
    return key;
  }

  // ---- blinks: the training clips' eyes, then the blinks learnt from them for the face model
  // (work/blinks.json), or why there are none (work/blinks.none, its reason).
  bool learn_blinks() {
    // New eyes mean a new fit: one predictor loaded for the clips' first worker and the mean frame.
    std::optional<face::DlibLandmarker> landmarker;
    const bool reused = eyes_fresh() || observe_eyes(nullptr, &landmarker.emplace());
    Json key = version_key();
    key["pass"] = "blinks";
    key["face"] = face_sha_;
    key["blink_model"] = face::BlinkModel::kVersion;
    key["eyes"] = Json::array();
    for (const Clip* clip : training_clips())
      if (!eyes_problems_.contains(clip->result.id)) key["eyes"].push_back(eyes_key(*clip));
    const std::vector<face::ClipEyes> eyes = read_all_eyes();
    const fs::path blinks = face::blinks_path_for(work_ / "face.aam"), none = work_ / "blinks.none";
    BlinkFigures& figures = report_.blinks;
    if (is_fresh(blinks, key)) {
      figures_of(face::BlinkModel::load(blinks), figures);
      return reused;
    }
    if (is_fresh(none, key)) {
      figures.problem = std::string(trim(read_file(none)));
      return reused;
    }
    std::error_code ignored;
    fs::remove(blinks, ignored);
    fs::remove(none, ignored);
    try {
      const face::AamModel aam = face::AamModel::load(work_ / "face.aam");
      if (!landmarker) landmarker.emplace();
      const face::BlinkPatchFrame frame(aam, work_ / "face.aam", *landmarker);
      const face::BlinkModel model = face::BlinkModel::learn(eyes, frame);
      model.save(blinks);
      record_key(blinks, key);
      figures_of(model, figures);
    } catch (const Error& e) {
      // Too few blinks (or no face in the mean frame): animate then keeps the eyes open.
      figures.problem = describe(e);
      warn("speaker build: no blinks: {}", figures.problem);
      write_text_atomically(none, figures.problem + "\n");
      record_key(none, key);
    }
    return false;
  }

  bool eyes_fresh() const {
    const std::vector<const Clip*> clips = training_clips();
    return std::all_of(clips.begin(), clips.end(),
                       [&](const Clip* clip) { return is_fresh(eyes_file(*clip), eyes_key(*clip)); });
  }

  // Every training clip's eyes read back from the cache (so that a resumed build learns from the
  // same numbers as an uninterrupted one), each clip's blinks counted in its result, and the
  // clips that showed no eyes listed in the report.
  std::vector<face::ClipEyes> read_all_eyes() {
    std::vector<face::ClipEyes> all;
    BlinkFigures& figures = report_.blinks;
    for (Clip& clip : clips_) {
      if (!usable_clip(clip) || clip.result.role != ClipRole::train) continue;
      if (const auto problem = eyes_problems_.find(clip.result.id); problem != eyes_problems_.end()) {
        figures.without_eyes.push_back(clip.result.id + ": " + problem->second);
        continue;
      }
      face::ClipEyes eyes = read_eyes(eyes_file(clip));
      const auto found =
          std::size_t(std::count_if(eyes.ratios.begin(), eyes.ratios.end(), [](double r) { return std::isfinite(r); }));
      if (found == 0) figures.without_eyes.push_back(clip.result.id + ": no face found in any frame");
      figures.clips += found > 0 ? 1 : 0;
      figures.frames += found;
      figures.blinks += eyes.blinks.size();
      clip.result.blinks = eyes.blinks.size();
      all.push_back(std::move(eyes));
    }
    return all;
  }

  static void figures_of(const face::BlinkModel& model, BlinkFigures& figures) {
    figures.learnt = true;
    figures.rate_per_minute = model.rate_per_minute;
    figures.duration_mean = model.duration_mean;
    figures.duration_sd = model.duration_sd;
  }

  // ---- measure: each model on the clean held-out tracks, generated from their phones.
  bool measure() {
    held_out_ = clean_tracks(ClipRole::held_out);
    if (held_out_.empty()) return true;
    std::vector<track::Track> tracks;
    std::vector<FeatureMatrix> held_out_audio;
    for (Clip* clip : held_out_) {
      clip->result.used = true;
      tracks.push_back(track::read_track(clip->track));
      held_out_audio.push_back(
          audio::video_frame_features(clip->result.media, tracks.back().fps, tracks.back().frames()));
    }
    const double spread = mean_absolute_deviation(tracks);
    for (const dynamics::ModelKind kind : options_.models) {
      const auto model = dynamics::load_model(work_ / (std::string(dynamics::kind_name(kind)) + ".json"));
      eval::TrajectoryComparison comparison(model->dim());
      for (std::size_t i = 0; i < tracks.size(); ++i) {
        // Phones the model did not fit are mapped to their backoff phone here, as the evaluation
        // does: the training warned about them once, the model would again for every clip.
        std::vector<phonetics::PhoneId> phones = tracks[i].phones;
        for (phonetics::PhoneId& phone : phones) phone = model->parents()[phone];
        comparison.add(model->most_likely(phones, dynamics::Generation::motion_filtered,
                                          dynamics::kDefaultResidualSeed, &held_out_audio[i]),
                       tracks[i].features);
      }
      HeldOutFigures figures;
      figures.model = dynamics::kind_name(kind);
      figures.clips = tracks.size();
      figures.frames = comparison.frames();
      figures.l1 = comparison.l1();
      figures.relative_l1 = spread > 0 ? figures.l1 / spread : 0.0;
      figures.rms = comparison.rms();
      figures.velocity_ratio = comparison.velocity_ratio();
      figures.acceleration_ratio = comparison.acceleration_ratio();
      figures.correlation = comparison.correlation();
      report_.held_out.push_back(figures);
    }
    return false;
  }

  // Σ|y − ȳ| / (T·d) over every frame and feature of the tracks, ȳ their mean face.
  static double mean_absolute_deviation(const std::vector<track::Track>& tracks) {
    Eigen::RowVectorXd mean = Eigen::RowVectorXd::Zero(tracks.front().dim());
    std::size_t frames = 0;
    for (const track::Track& track : tracks) {
      mean += track.features.colwise().sum();
      frames += track.frames();
    }
    mean /= double(frames);
    double total = 0;
    for (const track::Track& track : tracks) total += (track.features.rowwise() - mean).cwiseAbs().sum();
    return total / double(frames * std::size_t(mean.size()));
  }

  // ---- install: the models from the work folder into the speaker folder.
  bool install() const {
    std::vector<std::string> files{"aligner.hmm", "face.aam"};
    for (const dynamics::ModelKind kind : options_.models)
      files.push_back(std::string(dynamics::kind_name(kind)) + ".json");
    for (const fs::path& extra : face_extra_files(work_ / "face.aam"))
      if (fs::exists(extra)) {
        files.push_back(extra.filename().string());
      } else {
        std::error_code ignored;
        fs::remove(out_ / extra.filename(), ignored);  // an earlier build's, not this face's
      }
    bool reused = true;
    for (const std::string& file : files) {
      const std::string bytes = read_file(work_ / file);
      if (fs::exists(out_ / file) && read_file(out_ / file) == bytes) continue;
      write_text_atomically(out_ / file, bytes);
      reused = false;
    }
    return reused;
  }

  std::optional<PreviewClip> preview_inputs() const {
    if (held_out_.empty()) return std::nullopt;
    const Clip& clip = *held_out_.front();
    return PreviewClip{clip.result.id, clip.result.media, clip.alignment, clip.track};
  }

  ManifestInputs manifest_inputs() const {
    ManifestInputs inputs;
    inputs.models = options_.models;
    inputs.held_out = report_.held_out;
    for (const Clip& clip : clips_)
      inputs.clips.push_back({clip.result.id, clip.result.media, clip.result.transcript,
                              std::string(role_name(clip.result.role)), clip.media_sha, clip.transcript_sha,
                              clip.result.used, clip.result.problem});
    inputs.options =
        Json{{"annotate_frames", options_.annotate_frames},
             {"aligner", options_.adapt ? "adapted from a prior speaker's" : "flat start"},
             {"aligner_config",
              options_.aligner_config.empty() ? std::string() : media::sha256_of_file(options_.aligner_config)},
             {"short_pause", options_.short_pause},
             {"held_out",
              std::count_if(clips_.begin(), clips_.end(),
                            [](const Clip& c) { return usable_clip(c) && c.result.role == ClipRole::held_out; })},
             {"models", Json::array()}};
    for (const dynamics::ModelKind kind : options_.models)
      inputs.options["models"].push_back(dynamics::kind_name(kind));
    return inputs;
  }

  const SpeakerBuildOptions& options_;
  fs::path out_, work_, annotations_;
  std::vector<Clip> clips_;
  std::vector<Clip*> held_out_;
  std::string aligner_sha_, face_sha_;
  Json annotations_key_;
  std::map<std::string, std::string> eyes_problems_;  // training clip → why its eyes could not be read
  SpeakerBuildReport report_;
};

}  // namespace

void SpeakerBuildOptions::validate() const {
  if (inputs.empty()) throw UsageError("no recordings given (media files or folders)");
  if (output.empty()) throw UsageError("no speaker folder given (-o SPEAKER_DIR)");
  if (models.empty()) throw UsageError("--models names no dynamics model");
  if (annotate_frames < 20 || annotate_frames > 5000) throw UsageError("--annotate-frames must be 20 to 5000");
  if (held_out && *held_out > 1000) throw UsageError("--held-out must be at most 1000 clips");
  if (held_out && !held_out_list.empty()) throw UsageError("give --held-out or --held-out-list, not both");
  if (!adapt && !aligner_prior.empty()) throw UsageError("--adapt-from and --no-adapt: give one");
  if (adapt && (!aligner_config.empty() || !short_pause))
    throw UsageError("--aligner-config and --no-short-pause are a flat start's recipe: give --no-adapt with them");
  // The speaker folder inside a recordings folder would feed its own work files back as recordings.
  const fs::path speaker_folder = fs::weakly_canonical(fs::absolute(output));
  for (const fs::path& input : inputs) {
    const fs::path recordings = fs::weakly_canonical(fs::absolute(input));
    const auto [differs, rest] =
        std::mismatch(recordings.begin(), recordings.end(), speaker_folder.begin(), speaker_folder.end());
    if (differs == recordings.end())
      throw UsageError("the speaker folder must not be one of the recordings' folders, nor inside one", output);
  }
}

std::string SpeakerBuildReport::summary() const {
  std::size_t used = 0, train = 0, problems = 0;
  for (const ClipResult& clip : clips) {
    used += clip.used ? 1 : 0;
    train += clip.used && clip.role == ClipRole::train ? 1 : 0;
    problems += clip.used ? 0 : 1;
  }
  std::string figures;
  for (const HeldOutFigures& f : held_out)
    figures += fmt::format("; {} on {} held-out clips: relative L1 {:.2f}, velocity ratio {:.2f}", f.model, f.clips,
                           f.relative_l1, f.velocity_ratio);
  const std::string eyes = blinks.learnt
                               ? fmt::format("; {} blinks, {:.1f} a minute", blinks.blinks, blinks.rate_per_minute)
                               : std::string("; no blinks (see report/)");
  return fmt::format("speaker in {}: {} of {} clips used ({} to train){}{}{}", speaker_dir.string(), used, clips.size(),
                     train, problems ? fmt::format(", {} left out (see report/)", problems) : std::string(), figures,
                     eyes);
}

SpeakerBuildReport build_speaker(const SpeakerBuildOptions& options) {
  options.validate();
  return Builder(options).build();
}

void write_plan_options(const fs::path& jobs_dir, const SpeakerBuildOptions& options) {
  Json inputs = Json::array();
  for (const fs::path& input : options.inputs) inputs.push_back(fs::absolute(input).lexically_normal().string());
  Json models = Json::array();
  for (const dynamics::ModelKind kind : options.models) models.push_back(dynamics::kind_name(kind));
  Json plan{
      {"format", "lipmotion-speaker-plan"},
      {"version", 1},
      {"inputs", inputs},
      {"transcripts", options.transcripts.empty() ? std::string() : fs::absolute(options.transcripts).string()},
      {"models", models},
      {"annotate_frames", options.annotate_frames},
      {"adapt", options.adapt},
      {"aligner_prior", options.aligner_prior.empty() ? std::string() : fs::absolute(options.aligner_prior).string()},
      {"preview", options.preview},
      {"aligner_config",
       options.aligner_config.empty() ? std::string() : fs::absolute(options.aligner_config).string()},
      {"short_pause", options.short_pause}};
  if (options.held_out) plan["held_out"] = *options.held_out;
  if (!options.held_out_list.empty()) plan["held_out_list"] = fs::absolute(options.held_out_list).string();
  write_text_atomically(jobs_dir / "plan.json", plan.dump(2) + "\n");
}

SpeakerBuildOptions read_plan_options(const fs::path& jobs_dir) {
  const fs::path file = jobs_dir / "plan.json";
  SpeakerBuildOptions options;
  try {
    const Json plan = Json::parse(read_file(file));
    if (plan.at("format") != "lipmotion-speaker-plan" || plan.at("version") != 1)
      throw Error("not a speaker plan of this version", file);
    for (const Json& input : plan.at("inputs")) options.inputs.emplace_back(input.get<std::string>());
    options.transcripts = plan.at("transcripts").get<std::string>();
    options.models.clear();
    for (const Json& kind : plan.at("models")) options.models.push_back(dynamics::parse_kind(kind.get<std::string>()));
    options.annotate_frames = plan.at("annotate_frames").get<int>();
    options.preview = plan.at("preview").get<bool>();
    options.adapt = plan.at("adapt").get<bool>();
    options.aligner_prior = plan.at("aligner_prior").get<std::string>();
    options.aligner_config = plan.value("aligner_config", std::string());
    options.short_pause = plan.value("short_pause", true);
    if (plan.contains("held_out")) options.held_out = plan.at("held_out").get<std::size_t>();
    if (plan.contains("held_out_list")) options.held_out_list = plan.at("held_out_list").get<std::string>();
  } catch (const nlohmann::json::exception& e) {
    throw Error(fmt::format("not a speaker plan ({})", e.what()), file);
  }
  options.work = jobs_dir / "work";
  return options;
}

SpeakerPlan plan_speaker(const SpeakerBuildOptions& options, const fs::path& jobs_dir, const fs::path& lipmotion) {
  SpeakerBuildOptions planned = options;
  planned.output = jobs_dir;
  planned.work = jobs_dir / "work";
  planned.validate();
  ensure_directory(jobs_dir);
  write_plan_options(jobs_dir, planned);
  Builder builder(planned);
  builder.prepare();
  SpeakerPlan plan{jobs_dir / "jobs.txt", 0};
  std::string lines;
  const std::string jobs = shell_quoted(fs::absolute(jobs_dir).lexically_normal().string());
  for (const Clip& clip : builder.clips()) {
    if (!usable_clip(clip)) continue;
    lines += fmt::format("{} --quiet speaker clip {} {} --jobs 1\n", shell_quoted(lipmotion.string()), jobs,
                         shell_quoted(clip.result.id));
    ++plan.clips;
  }
  write_text_atomically(plan.jobs, lines);
  return plan;
}

void build_clip(const fs::path& jobs_dir, const std::string& id) {
  SpeakerBuildOptions options = read_plan_options(jobs_dir);
  options.output = jobs_dir;
  Builder(options).build_one(id);
}

}  // namespace lipmotion::speaker
