#include "speaker/segments.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <optional>

#include <fmt/format.h>

#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "media/audio_decoder.hpp"
#include "media/video_decoder.hpp"
#include "media/video_writer.hpp"

namespace lipmotion::speaker {
namespace fs = std::filesystem;
namespace {

constexpr int kSegmentSampleRate = 48000;

}  // namespace

std::vector<Segment> cut_at_cues(const fs::path& media, const std::vector<Cue>& cues, const fs::path& dir) {
  ensure_directory(dir);
  const media::AudioClip sound = media::decode_audio(media, kSegmentSampleRate);
  media::VideoDecoder video(media);
  const std::string stem = media.stem().string();
  std::vector<Segment> segments;
  std::vector<std::unique_ptr<media::VideoWriter>> writers(cues.size());
  std::vector<bool> finished(cues.size(), false);
  media::VideoFrame frame;
  auto open = [&](std::size_t k) {
    const Cue& cue = cues[k];
    const std::string id = fmt::format("{}_{:03d}", stem, k + 1);
    writers[k] =
        std::make_unique<media::VideoWriter>(dir / (id + ".mp4"), frame.width, frame.height, video.frame_rate());
    const auto first = std::size_t(std::clamp(std::llround((cue.start - sound.start_time) * kSegmentSampleRate), 0LL,
                                              static_cast<long long>(sound.samples.size())));
    const auto last =
        std::size_t(std::clamp(std::llround((cue.end - sound.start_time) * kSegmentSampleRate),
                               static_cast<long long>(first), static_cast<long long>(sound.samples.size())));
    writers[k]->set_audio(
        std::vector<float>(sound.samples.begin() + std::ptrdiff_t(first), sound.samples.begin() + std::ptrdiff_t(last)),
        kSegmentSampleRate);
    write_text_atomically(dir / (id + ".txt"), cue.text + "\n");
    segments.push_back({id, dir / (id + ".mp4"), dir / (id + ".txt")});
  };
  std::size_t first_open = 0;  // cues before it are finished: a frame need not look at them
  while (video.next_frame(frame)) {
    while (first_open < cues.size() && finished[first_open]) ++first_open;
    for (std::size_t k = first_open; k < cues.size(); ++k) {
      if (finished[k] || frame.time < cues[k].start) continue;
      if (frame.time >= cues[k].end) {
        if (writers[k]) writers[k]->finish();
        writers[k].reset();
        finished[k] = true;
        continue;
      }
      if (!writers[k]) open(k);
      writers[k]->write_frame(frame.rgb.data(), std::ptrdiff_t(frame.width) * 3);
    }
  }
  for (auto& writer : writers)
    if (writer) writer->finish();
  std::sort(segments.begin(), segments.end(), [](const Segment& a, const Segment& b) { return a.id < b.id; });
  return segments;
}

}  // namespace lipmotion::speaker
