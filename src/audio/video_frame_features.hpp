// What the audio says about the face at each video frame, for the dynamics models' audio
// conditioning (dynamics/audio_conditioning.hpp, docs/DYNAMICS.md "Audio conditioning").
//
// Per video frame t (at `fps`, t = 0 the first sample): the MFCC statics of HTK's MFCC_E at the
// aligner's analysis (25 ms Hamming windows every 10 ms, 26 mel channels: c1 … c12 and the raw log
// energy E) averaged over the 10 ms frames whose windows start within the video frame,
//   s_t = mean { m_j : j·10 ms ∈ [t/fps, (t+1)/fps) }   (the nearest frame when none starts there),
// minus their mean over the utterance, then their deltas at the video rate (HTK's regression over
// ±2 video frames): 26 values a frame. Video frames past the audio repeat its last frame. Digital
// silence (no spectrum: log energy LZERO) takes the quietest sounding frame's energy, so that it
// reads as quiet rather than as a number 10^10 away.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string_view>

#include "core/feature_matrix.hpp"
#include "core/frame_rate.hpp"
#include "media/audio_decoder.hpp"

namespace lipmotion::audio {

// Names the recipe above in model files: a model conditioned on other features must not load.
inline constexpr std::string_view kVideoFrameFeaturesName = "mfcc_e_statics_deltas_per_video_frame";
inline constexpr int kVideoFrameFeatureCount = 26;
// The clip's sample rate: the aligner's analysis rate.
inline constexpr int kVideoFrameFeatureSampleRate = 16000;

// `frames` rows of kVideoFrameFeatureCount columns. Error when the clip is not at
// kVideoFrameFeatureSampleRate, is shorter than one 25 ms window, or `frames` is 0.
FeatureMatrix video_frame_features(const media::AudioClip& clip, const FrameRate& fps, std::size_t frames);
// The same for a recording (any file FFmpeg reads), decoded at kVideoFrameFeatureSampleRate.
FeatureMatrix video_frame_features(const std::filesystem::path& recording, const FrameRate& fps, std::size_t frames);

}  // namespace lipmotion::audio
