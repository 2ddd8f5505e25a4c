#include "audio/mfcc_options.hpp"

#include <cmath>
#include <exception>
#include <limits>
#include <string>

#include <fmt/format.h>

#include "core/error.hpp"
#include "core/limits.hpp"
#include "core/log.hpp"
#include "core/text.hpp"

namespace lipmotion::audio {
namespace {

constexpr double kHundredNanoseconds = 1e-7;

double number_value(std::string_view name, std::string_view value) {
  const auto number = parse_number(value);
  if (!number) throw UsageError(std::string(name) + " must be a number, not '" + shorten(value) + "'");
  return *number;
}

int integer_value(std::string_view name, std::string_view value) {
  const auto number = parse_integer(value);
  if (!number || *number < -1000000000 || *number > 1000000000) {
    throw UsageError(std::string(name) + " must be an integer, not '" + shorten(value) + "'");
  }
  return static_cast<int>(*number);
}

bool boolean_value(std::string_view name, std::string_view value) {
  const std::string v = to_upper(trim(value));
  if (v == "T" || v == "TRUE") return true;
  if (v == "F" || v == "FALSE") return false;
  throw UsageError(std::string(name) + " must be T or F, not '" + shorten(value) + "'");
}

void require(bool condition, const std::string& message) {
  if (!condition) throw UsageError(message);
}

std::string number_text(double x) { return fmt::format("{:g}", x); }

}  // namespace

namespace {

// HTK truncates durations to whole samples ((int)(WINDOWSIZE / SOURCERATE)); the small margin keeps
// a product like 250000 x 1e-7 x 16000 from falling to 399.999... and losing a sample.
int whole_samples(double hundred_nanoseconds, int sample_rate) {
  const double samples = hundred_nanoseconds * kHundredNanoseconds * sample_rate;
  if (!(samples >= 0)) return 0;
  return samples < 2e9 ? static_cast<int>(samples + 1e-6) : std::numeric_limits<int>::max();
}

}  // namespace

int MfccOptions::window_samples() const { return whole_samples(window_size, sample_rate); }

int MfccOptions::shift_samples() const { return whole_samples(target_rate, sample_rate); }

int MfccOptions::static_dimension() const {
  return num_ceps + (target_kind.has(kZerothCepstrum) ? 1 : 0) + (target_kind.has(kEnergy) ? 1 : 0);
}

int MfccOptions::dimension() const {
  const int blocks = 1 + (target_kind.has(kDelta) ? 1 : 0) + (target_kind.has(kAcceleration) ? 1 : 0);
  return static_dimension() * blocks;
}

void MfccOptions::validate() const {
  require(sample_rate >= 1000 && sample_rate <= 384000,
          "the sample rate must be between 1000 and 384000 Hz, not " + std::to_string(sample_rate));
  require(target_kind.base == HtkBaseKind::mfcc,
          "TARGETKIND must be MFCC with qualifiers (_E _0 _D _A _Z), not " + target_kind.to_string());
  const std::uint16_t supported = kEnergy | kZerothCepstrum | kDelta | kAcceleration | kZeroMean;
  require((target_kind.qualifiers & ~supported) == 0,
          "TARGETKIND " + target_kind.to_string() + ": only the qualifiers _E _0 _D _A _Z are supported for analysis");
  require(!target_kind.has(kAcceleration) || target_kind.has(kDelta),
          "TARGETKIND " + target_kind.to_string() + ": _A needs _D");
  require(std::isfinite(target_rate) && target_rate > 0,
          "TARGETRATE must be positive, not " + number_text(target_rate));
  require(std::isfinite(window_size) && window_size > 0,
          "WINDOWSIZE must be positive, not " + number_text(window_size));
  require(window_samples() >= 16 && window_samples() <= (1 << 20),
          "WINDOWSIZE " + number_text(window_size) + " is " + std::to_string(window_samples()) + " samples at " +
              std::to_string(sample_rate) + " Hz; it must be 16 to 1048576");
  require(shift_samples() >= 1, "TARGETRATE " + number_text(target_rate) + " is less than one sample at " +
                                    std::to_string(sample_rate) + " Hz");
  require(std::isfinite(add_dither) && add_dither >= 0 && add_dither <= 32768,
          "ADDDITHER must be 0 to 32768, not " + number_text(add_dither));
  require(preemphasis >= 0 && preemphasis < 1, "PREEMCOEF must be in [0, 1), not " + number_text(preemphasis));
  require(num_chans >= 2 && num_chans <= 1000, "NUMCHANS must be 2 to 1000, not " + std::to_string(num_chans));
  require(num_ceps >= 1 && num_ceps < num_chans, "NUMCEPS must be at least 1 and less than NUMCHANS (" +
                                                     std::to_string(num_chans) + "), not " + std::to_string(num_ceps));
  require(cep_lifter >= 0, "CEPLIFTER must not be negative, not " + std::to_string(cep_lifter));
  const double nyquist = sample_rate / 2.0;
  const double lo = lo_freq < 0 ? 0.0 : lo_freq;
  const double hi = hi_freq < 0 ? nyquist : hi_freq;
  require(lo_freq == -1.0 || (lo_freq >= 0 && lo_freq < nyquist),
          "LOFREQ must be -1 or in [0, " + number_text(nyquist) + ") Hz, not " + number_text(lo_freq));
  require(hi_freq == -1.0 || (hi_freq > 0 && hi_freq <= nyquist),
          "HIFREQ must be -1 or in (0, " + number_text(nyquist) + "] Hz, not " + number_text(hi_freq));
  require(lo < hi, "LOFREQ (" + number_text(lo) + " Hz) must be below HIFREQ (" + number_text(hi) + " Hz)");
  require(delta_window >= 1 && delta_window <= 100,
          "DELTAWINDOW must be 1 to 100, not " + std::to_string(delta_window));
  require(acc_window >= 1 && acc_window <= 100, "ACCWINDOW must be 1 to 100, not " + std::to_string(acc_window));
  require(std::isfinite(energy_scale) && energy_scale > 0, "ESCALE must be positive, not " + number_text(energy_scale));
  require(std::isfinite(silence_floor) && silence_floor >= 0,
          "SILFLOOR must not be negative, not " + number_text(silence_floor));
}

namespace {

double source_rate_to_hz(std::string_view name, std::string_view value) {
  const double period = number_value(name, value);
  require(period > 0 && period * kHundredNanoseconds * 384000 >= 0.5,
          "SOURCERATE must be a sample period of at least 1/384000 s in 100 ns units, not " + std::string(value));
  return 1.0 / (period * kHundredNanoseconds);
}

// The setters, as plain function pointers so that the table is constant.
#define LIPMOTION_SETTER(expression)                                  \
  [](MfccOptions& o, std::string_view name, std::string_view value) { \
    (void)name;                                                       \
    expression;                                                       \
  }

constexpr HtkVariable kVariables[] = {
    {"SOURCERATE", "Analysis sample period in 100 ns (625 = 16 kHz; default: --sample-rate)",
     LIPMOTION_SETTER(o.sample_rate = static_cast<int>(std::lround(source_rate_to_hz(name, value))))},
    {"TARGETKIND", "MFCC with qualifiers _E _0 _D _A _Z (default MFCC_0)",
     LIPMOTION_SETTER(o.target_kind = ParameterKind::parse(value))},
    {"TARGETRATE", "Frame period in 100 ns (default 100000 = 10 ms)",
     LIPMOTION_SETTER(o.target_rate = number_value(name, value))},
    {"WINDOWSIZE", "Window length in 100 ns (default 250000 = 25 ms)",
     LIPMOTION_SETTER(o.window_size = number_value(name, value))},
    {"USEHAMMING", "Hamming window, T or F (default T)", LIPMOTION_SETTER(o.use_hamming = boolean_value(name, value))},
    {"ADDDITHER", "Amplitude of the uniform noise added to each sample, 16-bit scale (default 0: none)",
     LIPMOTION_SETTER(o.add_dither = number_value(name, value))},
    {"PREEMCOEF", "Pre-emphasis coefficient (default 0.97)",
     LIPMOTION_SETTER(o.preemphasis = number_value(name, value))},
    {"NUMCHANS", "Mel filters (default 26)", LIPMOTION_SETTER(o.num_chans = integer_value(name, value))},
    {"NUMCEPS", "Cepstra c1..cN (default 12)", LIPMOTION_SETTER(o.num_ceps = integer_value(name, value))},
    {"CEPLIFTER", "Cepstral lifter, 0 for none (default 22)",
     LIPMOTION_SETTER(o.cep_lifter = integer_value(name, value))},
    {"USEPOWER", "Filter the power spectrum, not the magnitude, T or F (default F)",
     LIPMOTION_SETTER(o.use_power = boolean_value(name, value))},
    {"LOFREQ", "Lowest filterbank frequency in Hz, -1 for 0 (default -1)",
     LIPMOTION_SETTER(o.lo_freq = number_value(name, value))},
    {"HIFREQ", "Highest filterbank frequency in Hz, -1 for Nyquist (default -1)",
     LIPMOTION_SETTER(o.hi_freq = number_value(name, value))},
    {"ZMEANSOURCE", "Remove each frame's mean first, T or F (default F)",
     LIPMOTION_SETTER(o.zero_mean_source = boolean_value(name, value))},
    {"RAWENERGY", "E before pre-emphasis and windowing, T or F (default T)",
     LIPMOTION_SETTER(o.raw_energy = boolean_value(name, value))},
    {"ENORMALISE", "Normalise E to the utterance's maximum, T or F (default F)",
     LIPMOTION_SETTER(o.normalise_energy = boolean_value(name, value))},
    {"ESCALE", "Scale of normalised E (default 0.1)", LIPMOTION_SETTER(o.energy_scale = number_value(name, value))},
    {"SILFLOOR", "Floor of normalised E, dB below the maximum (default 50)",
     LIPMOTION_SETTER(o.silence_floor = number_value(name, value))},
    {"DELTAWINDOW", "Delta regression half-window in frames (default 2)",
     LIPMOTION_SETTER(o.delta_window = integer_value(name, value))},
    {"ACCWINDOW", "Acceleration regression half-window in frames (default 2)",
     LIPMOTION_SETTER(o.acc_window = integer_value(name, value))},
};

#undef LIPMOTION_SETTER

}  // namespace

std::span<const HtkVariable> htk_variables() { return kVariables; }

bool MfccOptions::set(std::string_view full_name, std::string_view value) {
  std::string_view name = trim(full_name);
  if (const auto colon = name.rfind(':'); colon != std::string_view::npos) name = trim(name.substr(colon + 1));
  const std::string key = to_upper(name);
  value = trim(value);
  if (value.size() >= 2 && value.front() == '"' && value.back() == '"') value = value.substr(1, value.size() - 2);
  for (const HtkVariable& variable : kVariables) {
    if (variable.name == key) {
      variable.set(*this, variable.name, value);
      return true;
    }
  }
  return false;
}

namespace {

void parse_htk_config(const std::filesystem::path& path, MfccOptions& options) {
  // A configuration is a few lines: a megabyte is none.
  const std::string text = read_file_at_most(path, std::size_t(1) << 20);
  int line_number = 0;
  for (std::string_view line : split(text, '\n')) {
    ++line_number;
    if (const auto hash = line.find('#'); hash != std::string_view::npos) line = line.substr(0, hash);
    line = trim(line);
    if (line.empty()) continue;
    const auto equals = line.find('=');
    const std::string where = "line " + std::to_string(line_number);
    if (equals == std::string_view::npos || trim(line.substr(0, equals)).empty()) {
      throw Error(where + ": expected NAME = VALUE, got '" + shorten(line) + "'", path);
    }
    const std::string_view name = trim(line.substr(0, equals));
    try {
      if (!options.set(name, line.substr(equals + 1))) {
        warn("{}: {}: ignoring {} (not an MFCC analysis variable)", path.string(), where, shorten(name));
      }
    } catch (const UsageError& e) {
      throw Error(where + ": " + e.what(), path);
    }
  }
}

}  // namespace

void read_htk_config(const std::filesystem::path& path, MfccOptions& options) {
  reading(path, [&]() { parse_htk_config(path, options); });
}

}  // namespace lipmotion::audio
