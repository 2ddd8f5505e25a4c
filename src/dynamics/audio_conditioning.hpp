// Audio conditioning: what the speech's sound says about the face beyond its phones. A model's
// path is a function of the phones alone, yet two frames of the same phone look different as the
// voice is louder, faster or more open; the sound carries some of that. The conditioning adds to
// the model's path x (motion-filtered when the model has a filter) a correction predicted from the
// audio around each frame, a ridge regression per visemic phone class sharing a common part:
//
//   ŷ_t = x_t + S(c)_t,   c_t = W_0ᵀ z_t + W_{k(t)}ᵀ z_t + b_{k(t)} + b,
//
// z_t the audio features (audio/video_frame_features.hpp) of video frames t − K … t + K stacked
// (edge frames replicated), k(t) the class of frame t's phone (silence and breath; P B M; F V; the
// open vowels AA AE AH AO AW AY; the other vowels; the other consonants), and S a pass of the
// kernel [¼ ½ ¼] (edges replicated), which softens the jumps of the per-class part where the class
// changes. The weights minimise, over the training tracks' frames, the squared residual
// |y_t − x_t − c_t|² plus λ_k Σ_j s_j² w_jk² per face feature k (s_j² the training variance of
// design column j, the global intercept b unpenalised); λ_k is chosen from 1, 3, 10 … 10⁵ by
// squared error over 4 folds of the training sequences. The correction is fitted to the model's own
// path, so it only corrects what the model leaves: on GRID s1 it puts the mouth openings at open
// vowels, bilabials and silence on the speaker's (docs/EVALUATION.md). Audio unlike the speaker's
// (another voice, a synthesiser) lies outside what the regression learnt and can ask for any
// correction: the corrected path stays within the training tracks' range widened by a tenth on
// either side (or the path's own value where the path is beyond it). It needs the audio up to
// K + 2 + smoothing frames ahead (the stack, its deltas, the kernel) and the utterance's mean:
// generation from recorded speech (animate --audio, evaluate --audio, generate --audio); not live
// input, nor eSpeak's voice (another timbre than the speaker's).
#pragma once

#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "core/feature_matrix.hpp"
#include "dynamics/parameters.hpp"
#include "phonetics/phone_set.hpp"

namespace lipmotion::dynamics {

struct AudioConditioningOptions {
  // Learnt when the training tracks come with their audio (train --audio, speaker build); off: not
  // learnt even then.
  bool enabled = true;
  int context = 4;        // K: video frames of audio on either side of a frame
  bool per_class = true;  // the per-class part W_k, b_k beside the common one
  int smoothing = 1;      // passes of [¼ ½ ¼] over the correction (docs/EVALUATION.md chose 1)
  void validate() const;  // UsageError on absurd values
  nlohmann::json to_json() const;
};

// Its entry's version in the model file, raised when the fitting changes what it makes of the same
// data (cache keys): 2 added the bounds; an entry of version 1 loads without them.
inline constexpr int kAudioConditioningVersion = 2;

// The visemic class k(t) of a phone, 0 … kAudioPhoneClasses − 1, in the order above.
inline constexpr int kAudioPhoneClasses = 6;
int audio_phone_class(phonetics::PhoneId phone);

// One training sequence: the real track, the model's path for its phones, the phones (each
// frame's, as the model generates them) and the audio features (rows: frames; the same for all).
struct AudioConditioningSample {
  const FeatureMatrix* real = nullptr;
  const FeatureMatrix* path = nullptr;
  std::span<const phonetics::PhoneId> phones;
  const FeatureMatrix* audio = nullptr;
};

class AudioConditioning {
 public:
  // Error when the samples disagree in shape or have too few frames for the cross-validation.
  // `features` names the audio features' recipe (audio::kVideoFrameFeaturesName), kept so that a
  // caller can check it computes the same.
  static AudioConditioning fit(std::span<const AudioConditioningSample> samples,
                               const AudioConditioningOptions& options, std::string features, unsigned threads = 0);

  Eigen::Index dim() const { return weights_.cols(); }
  Eigen::Index audio_features() const { return audio_features_; }
  const std::string& feature_recipe() const { return features_; }
  const AudioConditioningOptions& options() const { return options_; }
  // λ_k chosen per face feature.
  const Eigen::VectorXd& lambdas() const { return lambdas_; }

  // The correction S(c) for a sequence (frames x dim): the audio features of its frames and the
  // phone of each (after backoff). Error when their lengths or the features' width disagree.
  FeatureMatrix correction(const FeatureMatrix& audio, std::span<const phonetics::PhoneId> phones) const;
  // path + correction(), each value kept within the bounds above.
  void correct(FeatureMatrix& path, const FeatureMatrix& audio, std::span<const phonetics::PhoneId> phones) const;
  // The bounds: the training tracks' range per feature widened by a tenth of it on either side.
  const Eigen::RowVectorXd& low() const { return bounds_.low; }
  const Eigen::RowVectorXd& high() const { return bounds_.high; }

  nlohmann::json to_json() const;
  // Error naming `source` on anything malformed.
  static AudioConditioning from_json(const nlohmann::json& json, Eigen::Index dim, const std::filesystem::path& source);

 private:
  AudioConditioningOptions options_;
  std::string features_;
  Eigen::Index audio_features_ = 0;
  Eigen::MatrixXd weights_;  // design columns x dim, in the design's order (see audio_conditioning.cpp)
  Eigen::VectorXd lambdas_;
  OutputBounds bounds_;
};

}  // namespace lipmotion::dynamics
