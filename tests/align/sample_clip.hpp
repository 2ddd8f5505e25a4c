// The streaming tests' speech: the embedded clip bbie9s at 16 kHz, decoded once.
#pragma once

#include <vector>

#include "media/audio_decoder.hpp"
#include "support/test_support.hpp"

namespace lipmotion::testing {

inline const std::vector<float>& clip_samples() {
  static const media::AudioClip clip = media::decode_audio(sample_video("bbie9s"), 16000);
  return clip.samples;
}

}  // namespace lipmotion::testing
