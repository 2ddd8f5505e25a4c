// The aligner's acoustic features: HTK MFCC_0_D_A (39 dimensions, 10 ms frames, 25 ms windows),
// by default with each utterance's cepstral mean removed (_Z). The configuration travels inside
// the model as HTK config text, so that alignment computes exactly what training did.
#pragma once

#include <filesystem>
#include <string>

#include "align/aligner.hpp"
#include "audio/mfcc_options.hpp"

namespace lipmotion::align {

audio::MfccOptions default_feature_options(bool cepstral_mean_normalisation = true);

// `NAME = VALUE` lines for every MFCC variable, and back (UsageError for a bad line).
std::string to_htk_config(const audio::MfccOptions& options);
audio::MfccOptions parse_htk_config(const std::string& text);

// Decodes the media file's audio and computes its features.
Utterance load_utterance(const std::filesystem::path& media, const audio::MfccOptions& options);

}  // namespace lipmotion::align
