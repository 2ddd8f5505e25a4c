// Face model speed: one frame's fit from the previous frame's result (what tracking costs per
// frame, decoding aside), one frame's rendering (synthesis and warp, encoding aside), the warp's
// sampling, and decoding plus tracking of a whole embedded clip; and on the same frame made into
// 720p (the face 5/3 larger, centred in 1280x720): dlib's detector (scaled down for it, or not),
// its predictor, and the fit through a FaceWindow.
// Run from the repository root: build/bench/bench_face
#include <benchmark/benchmark.h>

#include "face/aam_fit.hpp"
#include "face/face_window.hpp"
#include "face/render.hpp"
#include "face/tracker.hpp"
#include "media/video_decoder.hpp"

namespace lipmotion::face {
namespace {

const AamModel& model() {
  static const AamModel m = AamModel::load("models/grid_s1/face.aam");
  return m;
}

// The first frame of an embedded clip and the model's fit to it (started from dlib's points).
struct Scene {
  RgbImage frame;
  AamFit fit;
};
const Scene& scene() {
  static const Scene s = [] {
    media::VideoDecoder decoder("data/grid_s1/video/bbie9s.mpg");
    media::VideoFrame frame;
    decoder.next_frame(frame);
    Scene out;
    out.frame = RgbImage::copy_of(view_of(frame));
    DlibLandmarker landmarker;
    AamFitter fitter(model());
    out.fit = fitter.fit_from_points(
        out.frame.view(), select_scheme_points(*landmarker.detect_and_predict(out.frame.view()), model().scheme));
    return out;
  }();
  return s;
}

void fit_one_frame(benchmark::State& state) {
  AamFitter fitter(model());
  const Scene& s = scene();
  // Start a pixel off, as the previous frame's fit would be.
  const Similarity start = s.fit.pose.then({1, 0, 1.0, -0.5});
  for (auto _ : state) benchmark::DoNotOptimize(fitter.fit(s.frame.view(), s.fit.shape_params, start));
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(fit_one_frame)->Unit(benchmark::kMillisecond);

void render_one_frame(benchmark::State& state) {
  FaceRenderer renderer(model());
  const Scene& s = scene();
  RgbImage canvas = s.frame;
  for (auto _ : state) {
    renderer.draw(s.fit.combined, s.fit.pose, s.fit.gain, s.fit.bias, canvas);
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(render_one_frame)->Unit(benchmark::kMillisecond);

void sample_texture(benchmark::State& state) {
  const Scene& s = scene();
  const Points points = model().image_points(s.fit.shape_params, s.fit.pose);
  TextureVector texture(model().texture_size());
  for (auto _ : state) {
    model().warp().sample(s.frame.view(), points, texture.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(sample_texture)->Unit(benchmark::kMicrosecond);

// Decoding and tracking a 75-frame clip, dlib's first-frame detection included; the set-up
// (loading dlib's models, the fitter's tables) is outside the loop, as for a long video.
void track_clip(benchmark::State& state) {
  FaceTracker tracker(model(), TrackOptions{});
  for (auto _ : state) benchmark::DoNotOptimize(tracker.track("data/grid_s1/video/bbie9s.mpg"));
  state.SetItemsProcessed(state.iterations() * 75);
}
BENCHMARK(track_clip)->Unit(benchmark::kMillisecond);

// The scene's frame scaled by 5/3 into the middle of a grey 1280x720 frame, as `ffmpeg -vf
// scale=-2:480,pad=1280:720:(ow-iw)/2:(oh-ih)/2` makes it; and the fit's pose carried there.
constexpr double kHdScale = 5.0 / 3.0, kHdX = 340, kHdY = 120;
const RgbImage& hd_frame() {
  static const RgbImage hd = [] {
    const RgbImage& sd = scene().frame;
    RgbImage out(1280, 720, 128);
    for (int y = 0; y < int(sd.height * kHdScale); ++y)
      for (int x = 0; x < int(sd.width * kHdScale); ++x) {
        float rgb[3];
        sample_bilinear(sd.view(), float((x + 0.5) / kHdScale - 0.5), float((y + 0.5) / kHdScale - 0.5), rgb);
        for (int c = 0; c < 3; ++c) out.at(x + int(kHdX), y + int(kHdY))[c] = to_byte(rgb[c]);
      }
    return out;
  }();
  return hd;
}
Similarity to_hd() { return {kHdScale, 0, kHdX + (kHdScale - 1) / 2, kHdY + (kHdScale - 1) / 2}; }

// Argument: the longer side the detector sees (1280: the whole frame).
void detect_720p(benchmark::State& state) {
  DlibLandmarker landmarker(default_shape_predictor_path(), int(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(landmarker.detect(hd_frame().view()));
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(detect_720p)->Arg(kDefaultDetectSize)->Arg(1280)->Unit(benchmark::kMillisecond);

void predict_720p(benchmark::State& state) {
  DlibLandmarker landmarker;
  const FaceBox box = *landmarker.detect(hd_frame().view());
  for (auto _ : state) benchmark::DoNotOptimize(landmarker.predict(hd_frame().view(), box));
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(predict_720p)->Unit(benchmark::kMillisecond);

// What tracking costs per 720p frame, decoding aside: framing the window and the fit in it.
void fit_720p_frame(benchmark::State& state) {
  AamFitter fitter(model());
  FaceWindow window;
  const Scene& s = scene();
  const Similarity start = s.fit.pose.then({1, 0, 1.0, -0.5}).then(to_hd());
  const Points around = model().image_points(s.fit.shape_params, start);
  for (auto _ : state) {
    window.frame(hd_frame().view(), around, start.scale() / model().reference_pose.scale());
    benchmark::DoNotOptimize(fitter.fit(window.view(), s.fit.shape_params, start.then(window.to_window())));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(fit_720p_frame)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace lipmotion::face
