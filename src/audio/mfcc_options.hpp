// The MFCC configuration, by HTK's variable names (HTK Book, HParm), with the defaults of
// docs/FORMATS.md, "MFCC features". Set from an HTK config file and from options, then validate() (Kaldi style).
#pragma once

#include <filesystem>
#include <span>
#include <string_view>

#include "audio/parameter_kind.hpp"

namespace lipmotion::audio {

struct MfccOptions {
  // The analysis rate in Hz: audio is resampled to it before analysis. HTK's SOURCERATE
  // (in 100 ns units) sets it: SOURCERATE = 625 is 16 kHz.
  int sample_rate = 16000;
  ParameterKind target_kind{HtkBaseKind::mfcc, kZerothCepstrum};  // TARGETKIND = MFCC_0
  double target_rate = 100000.0;                                  // TARGETRATE: frame period, 100 ns units (10 ms)
  double window_size = 250000.0;                                  // WINDOWSIZE: 100 ns units (25 ms)
  bool use_hamming = true;                                        // USEHAMMING
  double preemphasis = 0.97;                                      // PREEMCOEF (0: none)
  int num_chans = 26;                                             // NUMCHANS: mel filters
  int num_ceps = 12;                                              // NUMCEPS: c1 ... cN
  int cep_lifter = 22;                                            // CEPLIFTER (0: no liftering)
  bool use_power = false;         // USEPOWER: filter the power, not the magnitude, spectrum
  double lo_freq = -1.0;          // LOFREQ in Hz (-1: 0 Hz)
  double hi_freq = -1.0;          // HIFREQ in Hz (-1: Nyquist)
  bool zero_mean_source = false;  // ZMEANSOURCE: remove each frame's mean before analysis
  bool raw_energy = true;         // RAWENERGY: E before pre-emphasis and windowing
  bool normalise_energy = false;  // ENORMALISE: E relative to the utterance's maximum
  double energy_scale = 0.1;      // ESCALE
  double silence_floor = 50.0;    // SILFLOOR in dB below the maximum
  // ADDDITHER: uniform noise of this amplitude (in the 16-bit sample scale) added to every sample,
  // so that digital silence has a finite log energy and spectrum. The noise is a fixed function
  // of the sample's index: the same file always gives the same features.
  double add_dither = 0.0;
  int delta_window = 2;  // DELTAWINDOW
  int acc_window = 2;    // ACCWINDOW

  // Throws UsageError naming the HTK variable that is out of range or unsupported.
  void validate() const;

  // Sets one HTK variable from its text value ("NUMCHANS", "24"); an optional module prefix
  // ("HPARM:") is ignored, names are case-insensitive. UsageError for a bad value. Returns false
  // for a variable that does not concern MFCC analysis (the caller may warn).
  bool set(std::string_view name, std::string_view value);

  // Frame geometry in samples at sample_rate.
  int window_samples() const;
  int shift_samples() const;
  // Columns per frame: static (num_ceps + _0 + _E), times 2 with _D, times 3 with _A.
  int dimension() const;
  int static_dimension() const;
};

// One HTK configuration variable that MfccOptions understands: its name, a line of help, and
// how its text value is set.
struct HtkVariable {
  std::string_view name;
  std::string_view help;
  void (*set)(MfccOptions& options, std::string_view name, std::string_view value);
};
std::span<const HtkVariable> htk_variables();

// Reads an HTK config file (lines `[MODULE:] NAME = VALUE`, `#` comments) into `options`.
// Variables that do not concern MFCC analysis are reported by a warning. Error naming the file and
// line for a malformed line or a bad value.
void read_htk_config(const std::filesystem::path& path, MfccOptions& options);

}  // namespace lipmotion::audio
