#include "align/recording_features.hpp"

#include <exception>

#include <fmt/format.h>

#include "align/corpus.hpp"
#include "audio/video_frame_features.hpp"
#include "core/error.hpp"
#include "media/audio_decoder.hpp"

namespace lipmotion::align {
namespace fs = std::filesystem;

RecordingFeatures::RecordingFeatures(const std::vector<fs::path>& roots) : roots_(roots) {
  CorpusOptions corpus;
  corpus.roots = roots;
  corpus.validate();
  for (const CorpusEntry& entry : list_corpus(corpus)) media_.emplace(entry.id, entry.media);
  if (media_.empty()) throw Error("no audio or video files found", roots.empty() ? fs::path() : roots.front());
}

FeatureMatrix RecordingFeatures::features(const std::string& id, const FrameRate& fps, std::size_t frames) const {
  const auto found = media_.find(id);
  if (found == media_.end())
    throw Error(fmt::format("no recording of the track {} among the audio files given", id), roots_.front());
  try {
    const media::AudioClip clip = media::decode_audio(found->second, audio::kVideoFrameFeatureSampleRate);
    const double track_seconds = fps.frame_time(static_cast<std::int64_t>(frames));
    if (clip.duration() + fps.frame_duration() < track_seconds)
      throw Error(fmt::format("its sound lasts {:.2f} s, the track {:.2f} s: the track was not made from it",
                              clip.duration(), track_seconds));
    return audio::video_frame_features(clip, fps, frames);
  } catch (const Error&) {
    std::throw_with_nested(Error("cannot take the audio features of the track " + id, found->second));
  }
}

}  // namespace lipmotion::align
