// HTK's MFCC (HTK Book §5.4, HSigP/HParm) of 16-bit-scaled mono samples. Per frame: optional zero
// mean, raw energy, pre-emphasis as HTK applies it within the frame, Hamming window, FFT to the
// next power of two, magnitude (or power) into HTK's triangular mel filters, log with floor 1.0,
// DCT with sqrt(2/NUMCHANS), cepstral liftering; C0 and log energy E as the kind asks. Over the
// utterance: energy normalisation (ENORMALISE), mean subtraction (_Z), then deltas (_D) and
// accelerations (_A) by HTK's regression formula with the edge frames replicated.
//
// Digital silence (a frame whose samples all round to 0 at 16 bits, e.g. zero padding, a noise
// gate, a synthesiser's pauses) has no spectrum: HTK gives it the floors (every log filterbank
// output log 1.0 = 0, log energy LZERO = -1e10), and so do we. Left at that, the floors would
// reach the frames that have sound: the cepstral mean would average them in, and the regression
// would carry LZERO into the deltas of the neighbouring frames (about 1e9). So the mean is taken
// over the frames with sound, and the regression runs within each run of frames of one kind,
// replicating the run's edge frames as at the utterance's ends. Audio without digital silence
// gets HTK's features exactly; with it, the frames with sound get what they would get if the
// digital silence were cut out (up to the mean's other frames).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "audio/mfcc_options.hpp"
#include "audio/real_fft.hpp"
#include "core/feature_matrix.hpp"
#include "media/audio_decoder.hpp"

namespace lipmotion::audio {

class MfccExtractor {
 public:
  // Validates the options (UsageError) and precomputes the window, filterbank and DCT.
  explicit MfccExtractor(const MfccOptions& options);

  const MfccOptions& options() const { return options_; }
  int window_samples() const { return window_samples_; }
  int shift_samples() const { return shift_samples_; }
  int fft_size() const { return static_cast<int>(fft_.size()); }
  // HTK's count: floor((N - window) / shift) + 1 frames start at sample 0, 0 when N < window.
  Eigen::Index frame_count(std::size_t samples) const;

  // frame_count() rows of options().dimension() columns in HTK's order: c1 ... cN, C0, E, then
  // the deltas of those, then the accelerations. Frames are computed on up to `threads` threads
  // (0: all cores); the result does not depend on it. Error when there is not one whole window.
  FeatureMatrix compute(std::span<const float> samples, unsigned threads = 1) const;

  // Per frame of compute(): whether it is digital silence (every sample of its window within half
  // a 16-bit step of 0). Never with ADDDITHER, whose noise gives every frame a spectrum.
  std::vector<bool> digital_silence(std::span<const float> samples) const;
  // The same judgement for one frame of window_samples() samples, for a stream.
  bool is_digital_silence(const float* frame) const;

  // The log mel filterbank outputs (NUMCHANS values, floored at log 1 = 0) of one frame of
  // window_samples() samples, for inspection.
  std::vector<double> log_filterbank(std::span<const float> frame) const;
  // Centre frequency of each mel filter, Hz.
  std::vector<double> filter_centres() const;

  struct Workspace;
  // One frame at a time, for a stream that never holds the whole utterance: the static features
  // (static_dimension() values) of the frame whose first sample is sample `first_sample` of the
  // stream, exactly (bit for bit) the row compute() makes before its utterance-wide steps
  // (ENORMALISE, _Z, _D, _A). Allocates nothing per frame.
  class FrameAnalyser {
   public:
    explicit FrameAnalyser(const MfccExtractor& extractor);
    ~FrameAnalyser();
    FrameAnalyser(const FrameAnalyser&) = delete;
    FrameAnalyser& operator=(const FrameAnalyser&) = delete;
    // `frame` holds window_samples() samples.
    void statics(const float* frame, std::uint64_t first_sample, double* row);

   private:
    const MfccExtractor& extractor_;
    std::unique_ptr<Workspace> workspace_;
  };

 private:
  Workspace make_workspace() const;
  // Dither (when ADDDITHER is set, a function of the sample index) and static_features().
  void frame_statics(const float* frame, std::uint64_t first_sample, Workspace& workspace, double* row) const;
  // Computes the log filterbank of the frame in `workspace` and the frame's log energy.
  double analyse_frame(const float* samples, Workspace& workspace) const;
  void static_features(const float* samples, Workspace& workspace, double* row) const;

  MfccOptions options_;
  int window_samples_;
  int shift_samples_;
  RealFft fft_;
  Eigen::VectorXf window_;
  // Each mel filter as its run of nonzero weights over consecutive FFT bins: each bin feeds at
  // most two filters, so this is a tenth of the work of a dense filterbank matrix.
  struct FilterSpan {
    Eigen::Index first_bin;
    Eigen::Index bins;
    Eigen::Index weight_offset;
  };
  std::vector<FilterSpan> filters_;
  Eigen::VectorXf filter_weights_;
  Eigen::Index first_bin_;  // the filterbank uses bins [first_bin_, last_bin_]
  Eigen::Index last_bin_;
  Eigen::MatrixXd cepstra_;  // (NUMCEPS [+ C0]) x channels: DCT rows with the lifter folded in
  std::vector<double> centres_mel_;
};

// HTK's regression: d_t = sum_{k=1..W} k (x_{t+k} - x_{t-k}) / (2 sum k^2), with x_{<0} = x_0 and
// x_{>T-1} = x_{T-1}.
FeatureMatrix regression_deltas(const FeatureMatrix& x, int window);

// Column names for CSV output: c1 ... cN, c0, e, then d_ and a_ prefixed (d_c1 ..., a_c1 ...).
std::vector<std::string> mfcc_column_names(const MfccOptions& options);

// The MFCC of a decoded clip; its sample rate must be options.sample_rate.
FeatureMatrix compute_mfcc(const media::AudioClip& clip, const MfccOptions& options, unsigned threads = 1);
FeatureMatrix compute_mfcc(std::span<const float> samples, const MfccOptions& options, unsigned threads = 1);

}  // namespace lipmotion::audio
