#include "face/annotate.hpp"

#include <algorithm>
#include <atomic>
#include <map>
#include <numeric>
#include <set>

#include <fmt/format.h>

#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "core/parallel.hpp"
#include "core/text.hpp"
#include "face/image.hpp"
#include "face/procrustes.hpp"
#include "media/video_decoder.hpp"

namespace lipmotion::face {

namespace fs = std::filesystem;

void AnnotateOptions::validate() const {
  if (frames < 3 || frames > 100000)
    throw UsageError(fmt::format("--frames must be between 3 and 100000, not {}", frames));
  if (detect_every < 1) throw UsageError(fmt::format("--detect-every must be at least 1, not {}", detect_every));
  if (sample_every < 0)
    throw UsageError(fmt::format("--sample-every must be 0 (automatic) or more, not {}", sample_every));
}

int sample_step(std::int64_t total_frames, int frames) {
  return int(std::max<std::int64_t>(1, total_frames / (std::int64_t(kCandidatesPerFrame) * std::max(1, frames))));
}

namespace {

// The detector's box for a face that moved from `then` to `now`: the box follows the similarity
// between the two shapes, so the predictor sees the face framed as the detector would frame it.
FaceBox follow(const FaceBox& box, const Points& then, const Points& now) {
  const Similarity motion = fit_similarity(then, now);
  const Eigen::Vector2d centre = motion.apply(Eigen::Vector2d((box.left + box.right) / 2, (box.top + box.bottom) / 2));
  const double half_w = (box.right - box.left) / 2 * motion.scale(),
               half_h = (box.bottom - box.top) / 2 * motion.scale();
  return {centre.x() - half_w, centre.y() - half_h, centre.x() + half_w, centre.y() + half_h};
}

}  // namespace

std::vector<std::optional<Points>> dlib_landmarks_of_video(const fs::path& video, DlibLandmarker& landmarker,
                                                           int detect_every, int every) {
  media::VideoDecoder decoder(video);
  media::VideoFrame frame;
  std::vector<std::optional<Points>> result;
  std::optional<FaceBox> box;
  Points at_detection, previous;
  std::int64_t last_detection = 0;
  while (decoder.next_frame(frame)) {
    if (frame.index % every != 0) {
      result.emplace_back();
      continue;
    }
    const ImageView image = view_of(frame);
    if (!box || frame.index - last_detection >= detect_every) {
      box = landmarker.detect(image);
      if (box) {
        at_detection = landmarker.predict(image, *box);
        previous = at_detection;
        last_detection = frame.index;
        result.emplace_back(at_detection);
      } else {
        result.emplace_back();
      }
      continue;
    }
    previous = landmarker.predict(image, follow(*box, at_detection, previous));
    result.emplace_back(previous);
  }
  return result;
}

std::vector<std::size_t> farthest_point_sample(const Eigen::MatrixXd& features, std::size_t count,
                                               double outlier_fraction) {
  const std::size_t n = std::size_t(features.rows());
  const Eigen::RowVectorXd mean = features.colwise().mean();
  const Eigen::VectorXd from_mean = (features.rowwise() - mean).rowwise().squaredNorm();
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return from_mean(a) < from_mean(b); });
  const std::size_t usable = std::max<std::size_t>(std::min(count, n), n - std::size_t(double(n) * outlier_fraction));
  std::vector<std::size_t> pool(order.begin(), order.begin() + std::ptrdiff_t(usable));
  std::vector<std::size_t> chosen;
  if (pool.empty() || count == 0) return chosen;
  Eigen::VectorXd nearest =
      Eigen::VectorXd::Constant(Eigen::Index(pool.size()), std::numeric_limits<double>::infinity());
  std::size_t next = 0;  // the pool is sorted by distance to the mean: its first is the most typical
  while (chosen.size() < std::min(count, pool.size())) {
    chosen.push_back(pool[next]);
    const Eigen::RowVectorXd picked = features.row(Eigen::Index(pool[next]));
    for (std::size_t i = 0; i < pool.size(); ++i)
      nearest(Eigen::Index(i)) =
          std::min(nearest(Eigen::Index(i)), (features.row(Eigen::Index(pool[i])) - picked).squaredNorm());
    nearest.maxCoeff(&next);
  }
  std::sort(chosen.begin(), chosen.end());
  return chosen;
}

std::string AnnotateReport::summary() const {
  return fmt::format("{} media files, {} frames, {} annotated (every {}), {} with a face; {} frames selected", media,
                     frames_seen, frames_annotated, sample_every, frames_with_face, selected);
}

std::vector<fs::path> expand_media_paths(const std::vector<fs::path>& paths) {
  static const std::set<std::string> kVideo = {".mpg", ".mpeg", ".mp4", ".m4v", ".mkv", ".mov", ".avi", ".webm"};
  std::vector<fs::path> files;
  for (const auto& path : paths) {
    if (!fs::is_directory(path)) {
      files.push_back(path);
      continue;
    }
    std::vector<fs::path> found;
    for (const auto& entry : fs::recursive_directory_iterator(path))
      if (entry.is_regular_file() && kVideo.count(to_lower(entry.path().extension().string())))
        found.push_back(entry.path());
    if (found.empty()) throw Error("no video files in this folder", path);
    std::sort(found.begin(), found.end());
    files.insert(files.end(), found.begin(), found.end());
  }
  return files;
}

int annotation_step(const std::vector<fs::path>& media, const AnnotateOptions& options) {
  if (options.sample_every != 0) return options.sample_every;
  std::int64_t total = 0;
  for (const auto& m : media) total += media::VideoDecoder(m).frame_count_estimate();
  return sample_step(total, options.frames);
}

std::vector<std::optional<Points>> annotation_landmarks(const fs::path& media, DlibLandmarker& landmarker,
                                                        const AnnotateOptions& options, int step) {
  return dlib_landmarks_of_video(media, landmarker, options.detect_every, step);
}

AnnotateReport annotate_media(const std::vector<fs::path>& inputs, const fs::path& out_dir,
                              const AnnotateOptions& options) {
  options.validate();
  const std::vector<fs::path> media = expand_media_paths(inputs);
  if (media.empty()) throw UsageError("no media files to annotate");
  std::map<std::string, fs::path> stems;
  for (const auto& m : media) {
    const auto [at, fresh] = stems.emplace(m.stem().string(), m);
    if (!fresh)
      throw UsageError(fmt::format("two media files have the same name '{}' ({} and {}): their frames would collide",
                                   m.stem().string(), at->second.string(), m.string()));
  }
  require_readable_file(options.predictor);
  const int step = annotation_step(media, options);

  // Pass 1: the predictor on every step-th frame of every clip.
  std::vector<std::vector<std::optional<Points>>> landmarks(media.size());
  for_each_with_landmarker(media.size(), "annotating", options.predictor, options.detect_size,
                           [&](std::size_t i, DlibLandmarker& landmarker) {
                             landmarks[i] = annotation_landmarks(media[i], landmarker, options, step);
                           });
  return annotate_from_landmarks(media, landmarks, step, out_dir, options);
}

void for_each_with_landmarker(std::size_t count, const std::string& label, const fs::path& predictor, int detect_size,
                              const std::function<void(std::size_t, DlibLandmarker&)>& work, DlibLandmarker* loaded) {
  const unsigned workers = std::max(1u, std::min<unsigned>(default_thread_count(), unsigned(count)));
  std::atomic<std::size_t> next{0};
  Progress progress(label, count);
  parallel_for(
      workers,
      [&](std::size_t worker) {
        std::optional<DlibLandmarker> own;
        DlibLandmarker& landmarker = worker == 0 && loaded != nullptr ? *loaded : own.emplace(predictor, detect_size);
        for (std::size_t i = next++; i < count; i = next++) {
          work(i, landmarker);
          progress.advance();
        }
      },
      workers);
}

AnnotateReport annotate_from_landmarks(const std::vector<fs::path>& media,
                                       const std::vector<std::vector<std::optional<Points>>>& landmarks, int step,
                                       const fs::path& out_dir, const AnnotateOptions& options) {
  if (landmarks.size() != media.size()) throw Error("internal error: landmarks and media differ in number");
  AnnotateReport report;
  report.media = media.size();
  report.sample_every = step;
  struct Candidate {
    std::size_t media, frame;
  };
  std::vector<Candidate> candidates;
  std::vector<Points> shapes;
  for (std::size_t i = 0; i < media.size(); ++i) {
    report.frames_seen += landmarks[i].size();
    report.frames_annotated +=
        (landmarks[i].size() + std::size_t(report.sample_every) - 1) / std::size_t(report.sample_every);
    bool any = false;
    for (std::size_t f = 0; f < landmarks[i].size(); ++f)
      if (landmarks[i][f]) {
        candidates.push_back({i, f});
        shapes.push_back(*landmarks[i][f]);
        any = true;
      }
    if (!any) report.media_without_face.push_back(media[i]);
  }
  report.frames_with_face = candidates.size();
  if (candidates.size() < 3)
    throw Error(fmt::format("found a face in only {} frames: too few to annotate", candidates.size()));

  // Mouth-and-jaw shape space: every shape aligned on all 68 points to the Procrustes mean, so
  // that the features say how the mouth and jaw move within the face.
  const ProcrustesResult aligned = generalised_procrustes(shapes, 20, 1e-8);
  std::vector<int> feature_points;
  for (int p = 4; p <= 12; ++p) feature_points.push_back(p);
  for (int p = 48; p < 68; ++p) feature_points.push_back(p);
  Eigen::MatrixXd features(Eigen::Index(shapes.size()), Eigen::Index(2 * feature_points.size()));
  for (std::size_t s = 0; s < shapes.size(); ++s)
    for (std::size_t k = 0; k < feature_points.size(); ++k) {
      features(Eigen::Index(s), Eigen::Index(2 * k)) = aligned.aligned[s](feature_points[k], 0);
      features(Eigen::Index(s), Eigen::Index(2 * k + 1)) = aligned.aligned[s](feature_points[k], 1);
    }
  const std::vector<std::size_t> chosen = farthest_point_sample(features, std::size_t(options.frames));

  // Pass 2: decode the clips that hold chosen frames again and write those frames.
  ensure_directory(out_dir);
  std::vector<std::vector<std::size_t>> wanted(media.size());
  for (std::size_t c : chosen) wanted[candidates[c].media].push_back(candidates[c].frame);
  std::vector<std::size_t> clips;
  for (std::size_t i = 0; i < media.size(); ++i)
    if (!wanted[i].empty()) clips.push_back(i);
  parallel_for(clips.size(), [&](std::size_t k) {
    const std::size_t i = clips[k];
    media::VideoDecoder decoder(media[i]);
    media::VideoFrame frame;
    std::size_t next = 0;
    while (next < wanted[i].size() && decoder.next_frame(frame)) {
      if (std::size_t(frame.index) != wanted[i][next]) continue;
      const std::string stem = fmt::format("{}_{:04d}", media[i].stem().string(), frame.index);
      write_png(out_dir / (stem + ".png"), view_of(frame));
      write_pts(out_dir / (stem + ".pts"), *landmarks[i][std::size_t(frame.index)]);
      ++next;
    }
  });
  report.selected = chosen.size();
  return report;
}

}  // namespace lipmotion::face
