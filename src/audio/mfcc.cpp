#include "audio/mfcc.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "core/error.hpp"
#include "core/parallel.hpp"

namespace lipmotion::audio {
namespace {

// HTK's mel scale.
double mel(double hz) { return 1127.0 * std::log(1.0 + hz / 700.0); }
double mel_to_hz(double m) { return 700.0 * (std::exp(m / 1127.0) - 1.0); }

// HTK's log energy of a frame whose energy is below MINLARG (an all-zero frame): LZERO.
constexpr double kMinLogArgument = 2.45e-308;
constexpr double kLogZero = -1.0e10;

// Frames per parallel work item: large enough that the per-item workspace costs nothing.
constexpr Eigen::Index kFramesPerBlock = 512;

// A sample below half a 16-bit step rounds to 0: digital silence.
constexpr float kDigitalSilence = 0.5f;

// Maximal runs [first, end) of frames that are all digital silence or all not.
std::vector<std::pair<Eigen::Index, Eigen::Index>> runs_of(const std::vector<bool>& silent) {
  std::vector<std::pair<Eigen::Index, Eigen::Index>> runs;
  const auto frames = static_cast<Eigen::Index>(silent.size());
  for (Eigen::Index first = 0, t = 1; t <= frames; ++t)
    if (t == frames || silent[static_cast<std::size_t>(t)] != silent[static_cast<std::size_t>(first)]) {
      runs.emplace_back(first, t);
      first = t;
    }
  return runs;
}

// Columns [first, first + count) become HTK's regression of columns [from, from + count), within
// each run (a single run: exactly HTK's, over the whole utterance).
void regress_within_runs(FeatureMatrix& features, Eigen::Index from, Eigen::Index first, Eigen::Index count, int window,
                         const std::vector<std::pair<Eigen::Index, Eigen::Index>>& runs) {
  for (const auto& [begin, end] : runs)
    features.block(begin, first, end - begin, count) =
        regression_deltas(features.block(begin, from, end - begin, count), window);
}

const MfccOptions& validated(const MfccOptions& options) {
  options.validate();
  return options;
}

}  // namespace

namespace {

// Uniform in [-1, 1), a fixed function of the sample index (splitmix64), so that dithered frames
// are the same whichever thread computes them.
float dither_noise(std::uint64_t index) {
  std::uint64_t z = index + 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  z ^= z >> 31;
  return static_cast<float>(static_cast<double>(z >> 11) * 0x1.0p-52 - 1.0);
}

}  // namespace

struct MfccExtractor::Workspace {
  std::vector<float> dithered;  // window_samples(), when ADDDITHER is set
  std::vector<float> frame;     // fft_size(): the windowed frame, zero padded
  RealFft::Workspace fft;
  Eigen::VectorXf spectrum;  // magnitude or power, bins 0 ... fft_size()/2
  Eigen::VectorXd log_filterbank;
};

MfccExtractor::MfccExtractor(const MfccOptions& options)
    : options_(validated(options)),
      window_samples_(options.window_samples()),
      shift_samples_(options.shift_samples()),
      fft_(std::bit_ceil(static_cast<std::size_t>(options.window_samples()))) {
  const int n = window_samples_;
  window_ = Eigen::VectorXf::Ones(n);
  if (options_.use_hamming) {
    for (int i = 0; i < n; ++i) {
      window_[i] = static_cast<float>(0.54 - 0.46 * std::cos(2.0 * std::numbers::pi * i / (n - 1)));
    }
  }

  // HTK's filterbank (HSigP InitFBank), with its 1-based FFT bin k at frequency (k-1) rate/N.
  const int fft_n = fft_size();
  const int half = fft_n / 2;
  const double rate = options_.sample_rate;
  const double mel_lo = options_.lo_freq < 0 ? 0.0 : mel(options_.lo_freq);
  const double mel_hi = mel(options_.hi_freq < 0 ? rate / 2 : options_.hi_freq);
  int k_lo = options_.lo_freq < 0 ? 2 : static_cast<int>(options_.lo_freq * fft_n / rate + 2.5);
  int k_hi = options_.hi_freq < 0 ? half : static_cast<int>(options_.hi_freq * fft_n / rate + 0.5);
  k_lo = std::max(k_lo, 2);
  k_hi = std::min(k_hi, half);
  const int channels = options_.num_chans;
  centres_mel_.resize(static_cast<std::size_t>(channels) + 2);  // [0] = mel_lo, [1..channels+1]
  centres_mel_[0] = mel_lo;
  for (int c = 1; c <= channels + 1; ++c) {
    centres_mel_[static_cast<std::size_t>(c)] = static_cast<double>(c) / (channels + 1) * (mel_hi - mel_lo) + mel_lo;
  }
  // Weights by filter and bin (0-based bin k - 1), then each filter's nonzero run.
  first_bin_ = k_lo - 1;
  last_bin_ = std::max<Eigen::Index>(k_hi - 1, first_bin_);
  Eigen::MatrixXf weights = Eigen::MatrixXf::Zero(channels, fft_n / 2 + 1);
  int chan = 1;
  for (int k = k_lo; k <= k_hi; ++k) {
    const double mel_k = mel((k - 1) * rate / fft_n);
    while (chan <= channels + 1 && centres_mel_[static_cast<std::size_t>(chan)] < mel_k) ++chan;
    const int lower = chan - 1;  // the filter whose upper slope holds bin k (0: none)
    const double low_weight =
        (centres_mel_[static_cast<std::size_t>(lower + 1)] - mel_k) /
        (centres_mel_[static_cast<std::size_t>(lower + 1)] - centres_mel_[static_cast<std::size_t>(lower)]);
    if (lower > 0) weights(lower - 1, k - 1) = static_cast<float>(low_weight);
    if (lower < channels) weights(lower, k - 1) = static_cast<float>(1.0 - low_weight);
  }
  std::vector<float> flat;
  for (int c = 0; c < channels; ++c) {
    Eigen::Index first = 0;
    Eigen::Index last = -1;
    for (Eigen::Index k = 0; k < weights.cols(); ++k) {
      if (weights(c, k) != 0.0f) {
        if (last < 0) first = k;
        last = k;
      }
    }
    filters_.push_back({first, last - first + 1, static_cast<Eigen::Index>(flat.size())});
    for (Eigen::Index k = first; k <= last; ++k) flat.push_back(weights(c, k));
  }
  filter_weights_ = Eigen::Map<const Eigen::VectorXf>(flat.data(), static_cast<Eigen::Index>(flat.size()));

  // DCT-II rows sqrt(2/C) cos(pi j (m - 0.5) / C), each times its lifter 1 + L/2 sin(pi j / L);
  // C0 = sqrt(2/C) sum of the log filterbank, unliftered.
  const int ceps = options_.num_ceps;
  const bool c0 = options_.target_kind.has(kZerothCepstrum);
  cepstra_.resize(ceps + (c0 ? 1 : 0), channels);
  const double scale = std::sqrt(2.0 / channels);
  for (int j = 1; j <= ceps; ++j) {
    const double lifter = options_.cep_lifter > 0
                              ? 1.0 + options_.cep_lifter / 2.0 * std::sin(std::numbers::pi * j / options_.cep_lifter)
                              : 1.0;
    for (int m = 0; m < channels; ++m) {
      cepstra_(j - 1, m) = lifter * scale * std::cos(std::numbers::pi * j * (m + 0.5) / channels);
    }
  }
  if (c0) cepstra_.row(ceps).setConstant(scale);
}

Eigen::Index MfccExtractor::frame_count(std::size_t samples) const {
  if (samples < static_cast<std::size_t>(window_samples_)) return 0;
  return static_cast<Eigen::Index>((samples - static_cast<std::size_t>(window_samples_)) /
                                   static_cast<std::size_t>(shift_samples_)) +
         1;
}

MfccExtractor::Workspace MfccExtractor::make_workspace() const {
  Workspace w;
  if (options_.add_dither > 0) w.dithered.resize(static_cast<std::size_t>(window_samples_));
  w.frame.assign(static_cast<std::size_t>(fft_size()), 0.0f);
  w.fft = fft_.make_workspace();
  w.spectrum.resize(fft_size() / 2 + 1);
  w.log_filterbank.resize(options_.num_chans);
  return w;
}

double MfccExtractor::analyse_frame(const float* __restrict samples, Workspace& w) const {
  const int n = window_samples_;
  const Eigen::Map<const Eigen::VectorXf> frame(samples, n);
  const float mean = options_.zero_mean_source ? frame.mean() : 0.0f;
  double energy = 0.0;
  if (options_.raw_energy) energy = (frame.array() - mean).cast<double>().square().sum();

  // HTK pre-emphasises the (zero-meaned) frame alone, s'_i = s_i - k s_{i-1} and s'_0 = (1 - k) s_0,
  // then windows it; one pass, with the mean folded in: (s_i - m) - k (s_{i-1} - m).
  const float k = static_cast<float>(options_.preemphasis);
  const float mean_left = mean * (1.0f - k);
  const float* __restrict window = window_.data();
  float* __restrict x = w.frame.data();
  x[0] = (samples[0] - mean) * (1.0f - k) * window[0];
  for (int i = 1; i < n; ++i) x[i] = (samples[i] - k * samples[i - 1] - mean_left) * window[i];
  if (!options_.raw_energy) energy = Eigen::Map<const Eigen::VectorXf>(x, n).cast<double>().squaredNorm();

  fft_.power_spectrum(w.frame, {w.spectrum.data(), static_cast<std::size_t>(w.spectrum.size())}, w.fft);
  if (!options_.use_power) {
    float* __restrict bins = w.spectrum.data();
    for (Eigen::Index b = first_bin_; b <= last_bin_; ++b) bins[b] = std::sqrt(bins[b]);
  }
  for (std::size_t c = 0; c < filters_.size(); ++c) {
    const FilterSpan& f = filters_[c];
    w.log_filterbank[static_cast<Eigen::Index>(c)] = std::log(
        std::max(1.0f, filter_weights_.segment(f.weight_offset, f.bins).dot(w.spectrum.segment(f.first_bin, f.bins))));
  }
  return energy < kMinLogArgument ? kLogZero : std::log(energy);
}

void MfccExtractor::static_features(const float* samples, Workspace& w, double* row) const {
  const double log_energy = analyse_frame(samples, w);
  Eigen::Map<Eigen::VectorXd> cepstra(row, cepstra_.rows());
  cepstra.noalias() = cepstra_ * w.log_filterbank;
  if (options_.target_kind.has(kEnergy)) row[cepstra_.rows()] = log_energy;
}

void MfccExtractor::frame_statics(const float* frame, std::uint64_t first_sample, Workspace& w, double* row) const {
  if (options_.add_dither > 0) {
    const auto amplitude = static_cast<float>(options_.add_dither);
    for (int i = 0; i < window_samples_; ++i)
      w.dithered[static_cast<std::size_t>(i)] =
          frame[i] + amplitude * dither_noise(first_sample + static_cast<std::uint64_t>(i));
    frame = w.dithered.data();
  }
  static_features(frame, w, row);
}

MfccExtractor::FrameAnalyser::FrameAnalyser(const MfccExtractor& extractor)
    : extractor_(extractor), workspace_(std::make_unique<Workspace>(extractor.make_workspace())) {}

MfccExtractor::FrameAnalyser::~FrameAnalyser() = default;

void MfccExtractor::FrameAnalyser::statics(const float* frame, std::uint64_t first_sample, double* row) {
  extractor_.frame_statics(frame, first_sample, *workspace_, row);
}

FeatureMatrix MfccExtractor::compute(std::span<const float> samples, unsigned threads) const {
  const Eigen::Index frames = frame_count(samples.size());
  if (frames == 0) {
    throw Error("the audio (" + std::to_string(samples.size()) + " samples) is shorter than one analysis window (" +
                std::to_string(window_samples_) + " samples)");
  }
  const int statics = options_.static_dimension();
  FeatureMatrix features(frames, options_.dimension());

  const auto blocks = static_cast<std::size_t>((frames + kFramesPerBlock - 1) / kFramesPerBlock);
  parallel_for(
      blocks,
      [&](std::size_t block) {
        Workspace w = make_workspace();
        const Eigen::Index begin = static_cast<Eigen::Index>(block) * kFramesPerBlock;
        const Eigen::Index end = std::min(frames, begin + kFramesPerBlock);
        for (Eigen::Index t = begin; t < end; ++t)
          frame_statics(samples.data() + t * shift_samples_, static_cast<std::uint64_t>(t * shift_samples_), w,
                        features.row(t).data());
      },
      threads == 0 ? 0 : std::min<unsigned>(threads, static_cast<unsigned>(blocks)));

  if (options_.target_kind.has(kEnergy) && options_.normalise_energy) {
    // HTK's NormaliseLogEnergy: floor at SILFLOOR dB below the maximum, then 1 - (max - e) ESCALE.
    auto energy = features.col(statics - 1);
    const double max_energy = energy.maxCoeff();
    const double floor = max_energy - options_.silence_floor * std::log(10.0) / 10.0;
    energy = (1.0 - (max_energy - energy.array().max(floor)) * options_.energy_scale).matrix();
  }
  const std::vector<bool> silent = digital_silence(samples);
  const auto sound_frames = static_cast<Eigen::Index>(std::count(silent.begin(), silent.end(), false));
  if (options_.target_kind.has(kZeroMean)) {
    // The static cepstra (c1 ... cN and C0) lose their mean over the utterance's frames with sound
    // (over all when it has none); E keeps its own.
    const int cepstral = static_cast<int>(cepstra_.rows());
    auto block = features.leftCols(cepstral);
    if (sound_frames == frames || sound_frames == 0) {
      block.rowwise() -= block.colwise().mean().eval();
    } else {
      Eigen::RowVectorXd sum = Eigen::RowVectorXd::Zero(cepstral);
      for (Eigen::Index t = 0; t < frames; ++t)
        if (!silent[static_cast<std::size_t>(t)]) sum += block.row(t);
      block.rowwise() -= (sum / static_cast<double>(sound_frames)).eval();
    }
  }
  const auto runs = runs_of(silent);
  if (options_.target_kind.has(kDelta)) regress_within_runs(features, 0, statics, statics, options_.delta_window, runs);
  if (options_.target_kind.has(kAcceleration))
    regress_within_runs(features, statics, 2 * statics, statics, options_.acc_window, runs);
  return features;
}

std::vector<bool> MfccExtractor::digital_silence(std::span<const float> samples) const {
  const Eigen::Index frames = frame_count(samples.size());
  std::vector<bool> silent(static_cast<std::size_t>(frames), false);
  for (Eigen::Index t = 0; t < frames; ++t)
    silent[static_cast<std::size_t>(t)] = is_digital_silence(samples.data() + t * shift_samples_);
  return silent;
}

bool MfccExtractor::is_digital_silence(const float* frame) const {
  return options_.add_dither <= 0 &&
         std::none_of(frame, frame + window_samples_, [](float s) { return std::abs(s) >= kDigitalSilence; });
}

std::vector<double> MfccExtractor::log_filterbank(std::span<const float> frame) const {
  if (frame.size() != static_cast<std::size_t>(window_samples_)) {
    throw Error("a frame must have " + std::to_string(window_samples_) + " samples, not " +
                std::to_string(frame.size()));
  }
  Workspace w = make_workspace();
  analyse_frame(frame.data(), w);
  return {w.log_filterbank.data(), w.log_filterbank.data() + w.log_filterbank.size()};
}

std::vector<double> MfccExtractor::filter_centres() const {
  std::vector<double> hz;
  for (std::size_t c = 1; c + 1 < centres_mel_.size(); ++c) hz.push_back(mel_to_hz(centres_mel_[c]));
  return hz;
}

FeatureMatrix regression_deltas(const FeatureMatrix& x, int window) {
  const Eigen::Index frames = x.rows();
  double denominator = 0.0;
  for (int k = 1; k <= window; ++k) denominator += 2.0 * k * k;
  FeatureMatrix deltas = FeatureMatrix::Zero(frames, x.cols());
  for (Eigen::Index t = 0; t < frames; ++t) {
    for (int k = 1; k <= window; ++k) {
      const Eigen::Index ahead = std::min<Eigen::Index>(t + k, frames - 1);
      const Eigen::Index behind = std::max<Eigen::Index>(t - k, 0);
      deltas.row(t) += k * (x.row(ahead) - x.row(behind));
    }
  }
  deltas /= denominator;
  return deltas;
}

std::vector<std::string> mfcc_column_names(const MfccOptions& options) {
  std::vector<std::string> statics;
  for (int j = 1; j <= options.num_ceps; ++j) statics.push_back(fmt::format("c{}", j));
  if (options.target_kind.has(kZerothCepstrum)) statics.push_back("c0");
  if (options.target_kind.has(kEnergy)) statics.push_back("e");
  std::vector<std::string> names = statics;
  const auto add_prefixed = [&](std::string_view prefix) {
    for (const auto& name : statics) names.push_back(fmt::format("{}{}", prefix, name));
  };
  if (options.target_kind.has(kDelta)) add_prefixed("d_");
  if (options.target_kind.has(kAcceleration)) add_prefixed("a_");
  return names;
}

FeatureMatrix compute_mfcc(std::span<const float> samples, const MfccOptions& options, unsigned threads) {
  return MfccExtractor(options).compute(samples, threads);
}

FeatureMatrix compute_mfcc(const media::AudioClip& clip, const MfccOptions& options, unsigned threads) {
  if (clip.sample_rate != options.sample_rate) {
    throw Error("the audio is at " + std::to_string(clip.sample_rate) + " Hz but the analysis is at " +
                std::to_string(options.sample_rate) + " Hz");
  }
  return compute_mfcc(clip.samples, options, threads);
}

}  // namespace lipmotion::audio
