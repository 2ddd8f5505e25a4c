// OpenCV contrib's FacemarkAAM on the same task as `lipmotion aam evaluate`, for comparison only
// (not part of the build: bench/facemark_aam_compare.sh compiles it against the system's OpenCV).
//
//   facemark_aam_compare TRAIN_DIR TEST_DIR…
//
// Trains FacemarkAAM on TRAIN_DIR's frames (*.png with 68-point *.pts from `aam annotate`), then
// fits every frame of each TEST_DIR (all frames of one clip, with dlib's points as the reference),
// started from dlib's points on the clip's first frame and from its own previous fit afterwards.
// Prints the 23-point error in % of the outer eye-corner distance, the jitter, and frames/s.
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <opencv2/face.hpp>
#include <opencv2/imgcodecs.hpp>

namespace fs = std::filesystem;
using Shape = std::vector<cv::Point2f>;

constexpr std::array<int, 23> kPaper = {36, 39, 42, 45, 48, 50, 51, 52, 54, 56, 57, 58,
                                        62, 66, 4,  5,  6,  7,  8,  9,  10, 11, 12};

Shape read_pts(const fs::path& path) {
  std::ifstream in(path);
  std::string line;
  Shape shape;
  bool inside = false;
  while (std::getline(in, line)) {
    if (line.rfind("{", 0) == 0) {
      inside = true;
      continue;
    }
    if (line.rfind("}", 0) == 0) break;
    if (!inside) continue;
    std::istringstream s(line);
    float x = 0, y = 0;
    s >> x >> y;
    shape.emplace_back(x, y);
  }
  return shape;
}

std::vector<fs::path> frames_in(const fs::path& dir) {
  std::vector<fs::path> frames;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".png") frames.push_back(e.path());
  std::sort(frames.begin(), frames.end());
  return frames;
}

// Least-squares similarity from `from` to `to`: scale, rotation matrix and translation.
void similarity(const Shape& from, const Shape& to, float& scale, cv::Mat& rotation, cv::Point2f& translation) {
  cv::Point2f cf(0, 0), ct(0, 0);
  for (std::size_t i = 0; i < from.size(); ++i) {
    cf += from[i];
    ct += to[i];
  }
  cf /= float(from.size());
  ct /= float(to.size());
  double sxx = 0, sxy = 0, norm = 0;
  for (std::size_t i = 0; i < from.size(); ++i) {
    const cv::Point2f f = from[i] - cf, t = to[i] - ct;
    sxx += f.x * t.x + f.y * t.y;
    sxy += f.x * t.y - f.y * t.x;
    norm += f.x * f.x + f.y * f.y;
  }
  const double a = sxx / norm, b = sxy / norm;
  scale = float(std::hypot(a, b));
  const float c = float(a / scale), s = float(b / scale);
  rotation = (cv::Mat_<float>(2, 2) << c, -s, s, c);
  // FacemarkAAM places its base shape as scale * R * s0 + t, with s0 already centred.
  translation = ct - cv::Point2f(scale * (c * cf.x - s * cf.y), scale * (s * cf.x + c * cf.y));
}

double error_23(const Shape& fit, const Shape& truth) {
  const double eye = cv::norm(truth[36] - truth[45]);
  double sum = 0;
  for (int i : kPaper) sum += cv::norm(fit[i] - truth[i]);
  return sum / kPaper.size() / eye;
}

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: facemark_aam_compare TRAIN_DIR TEST_DIR...\n");
    return 2;
  }
  cv::face::FacemarkAAM::Params params;
  params.save_model = false;
  params.verbose = false;
  cv::Ptr<cv::face::FacemarkAAM> facemark = cv::face::FacemarkAAM::create(params);
  const auto train = frames_in(argv[1]);
  for (const auto& f : train) {
    fs::path pts = f;
    pts.replace_extension(".pts");
    facemark->addTrainingSample(cv::imread(f.string()), read_pts(pts));
  }
  auto start = std::chrono::steady_clock::now();
  facemark->training();
  const double train_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  cv::face::FacemarkAAM::Data data;
  facemark->getData(&data);
  std::printf("trained on %zu frames in %.1f s\n", train.size(), train_seconds);

  double error_sum = 0, jitter_sum = 0, fit_seconds = 0;
  std::size_t frames = 0, jitter_count = 0;
  for (int a = 2; a < argc; ++a) {
    const auto test = frames_in(argv[a]);
    Shape previous;
    std::vector<Shape> fits, truths;
    for (const auto& f : test) {
      fs::path pts = f;
      pts.replace_extension(".pts");
      const Shape truth = read_pts(pts);
      const cv::Mat image = cv::imread(f.string());
      float scale = 1;
      cv::Mat rotation;
      cv::Point2f translation;
      similarity(data.s0, previous.empty() ? truth : previous, scale, rotation, translation);
      std::vector<cv::face::FacemarkAAM::Config> config = {
          cv::face::FacemarkAAM::Config(rotation, translation, scale, 0)};
      std::vector<cv::Rect> faces = {cv::Rect(0, 0, image.cols, image.rows)};
      std::vector<Shape> result;
      start = std::chrono::steady_clock::now();
      facemark->fitConfig(image, faces, result, config);
      fit_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      previous = result.at(0);
      fits.push_back(previous);
      truths.push_back(truth);
      error_sum += error_23(previous, truth);
      ++frames;
    }
    for (std::size_t t = 1; t + 1 < fits.size(); ++t) {
      const double eye = cv::norm(truths[t][36] - truths[t][45]);
      double sum = 0;
      for (int i : kPaper) sum += cv::norm(fits[t + 1][i] - 2 * fits[t][i] + fits[t - 1][i]);
      jitter_sum += sum / kPaper.size() / eye;
      ++jitter_count;
    }
    std::printf("%s: %zu frames\n", argv[a], test.size());
  }
  std::printf("FacemarkAAM: error %.2f%% of eye distance, jitter %.3f%%, %.2f frames/s (fitting only), %zu frames\n",
              100 * error_sum / double(frames), 100 * jitter_sum / double(jitter_count), double(frames) / fit_seconds,
              frames);
  return 0;
}
