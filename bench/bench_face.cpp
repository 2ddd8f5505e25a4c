// Face model speed: one frame's fit from the previous frame's result (what tracking costs per
// frame, decoding aside), one frame's rendering (synthesis and warp, encoding aside), the warp's
// sampling, and decoding plus tracking of a whole embedded clip.
// Run from the repository root: build/bench/bench_face
#include <benchmark/benchmark.h>

#include "face/aam_fit.hpp"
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
    VideoDecoder decoder("data/grid_s1/video/bbie9s.mpg");
    VideoFrame frame;
    decoder.next_frame(frame);
    Scene out;
    out.frame = RgbImage::copy_of(view_of(frame));
    DlibLandmarker landmarker;
    AamFitter fitter(model());
    out.fit = fitter.fit_from_points(out.frame.view(),
                                     select_scheme_points(*landmarker.detect_and_predict(out.frame.view()), model().scheme));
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

}  // namespace
}  // namespace lipmotion::face
