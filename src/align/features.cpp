#include "align/features.hpp"

#include <algorithm>

#include <fmt/format.h>

#include "audio/mfcc.hpp"
#include "core/error.hpp"
#include "core/text.hpp"
#include "media/audio_decoder.hpp"

namespace lipmotion::align {

audio::MfccOptions default_feature_options(bool cepstral_mean_normalisation) {
  audio::MfccOptions options;
  options.target_kind = audio::ParameterKind::parse(cepstral_mean_normalisation ? "MFCC_0_D_A_Z" : "MFCC_0_D_A");
  return options;
}

std::string to_htk_config(const audio::MfccOptions& o) {
  const auto flag = [](bool b) { return b ? "T" : "F"; };
  // SOURCERATE is the sample period in 100 ns units.
  return fmt::format(
             "SOURCERATE = {}\nTARGETKIND = {}\nTARGETRATE = {}\nWINDOWSIZE = {}\nUSEHAMMING = {}\nPREEMCOEF = {}\n"
             "NUMCHANS = {}\nNUMCEPS = {}\nCEPLIFTER = {}\nUSEPOWER = {}\nLOFREQ = {}\nHIFREQ = {}\nZMEANSOURCE = {}\n"
             "RAWENERGY = {}\nENORMALISE = {}\nESCALE = {}\nSILFLOOR = {}\nDELTAWINDOW = {}\nACCWINDOW = {}\n",
             1e7 / o.sample_rate, o.target_kind.to_string(), o.target_rate, o.window_size, flag(o.use_hamming),
             o.preemphasis, o.num_chans, o.num_ceps, o.cep_lifter, flag(o.use_power), o.lo_freq, o.hi_freq,
             flag(o.zero_mean_source), flag(o.raw_energy), flag(o.normalise_energy), o.energy_scale, o.silence_floor,
             o.delta_window, o.acc_window) +
         // Only when set, so that the configuration of models trained without it reads as before.
         (o.add_dither > 0 ? fmt::format("ADDDITHER = {}\n", o.add_dither) : std::string());
}

audio::MfccOptions parse_htk_config(const std::string& text) {
  audio::MfccOptions options;
  for (std::string_view line : split(text, '\n')) {
    line = trim(line);
    if (line.empty()) continue;
    const auto equals = line.find('=');
    if (equals == std::string_view::npos)
      throw UsageError("feature configuration line without '=': " + std::string(line));
    if (!options.set(trim(line.substr(0, equals)), trim(line.substr(equals + 1))))
      throw UsageError("feature configuration has an unknown variable: " + std::string(line));
  }
  options.validate();
  return options;
}

Utterance load_utterance(const std::filesystem::path& media, const audio::MfccOptions& options) {
  const media::AudioClip clip = media::decode_audio(media, options.sample_rate);
  Utterance utterance;
  utterance.duration = clip.duration();
  utterance.frame_shift = options.target_rate * 1e-7;
  if (clip.size() < static_cast<std::size_t>(options.window_samples()))
    throw Error(fmt::format("the audio is too short to align ({:.3f} s)", clip.duration()), media);
  try {
    const audio::MfccExtractor extractor(options);
    utterance.features = extractor.compute(clip.samples);
    std::vector<bool> silent = extractor.digital_silence(clip.samples);
    if (std::find(silent.begin(), silent.end(), true) != silent.end()) utterance.digital_silence = std::move(silent);
  } catch (const Error&) {
    std::throw_with_nested(Error("cannot compute its features", media));
  }
  return utterance;
}

}  // namespace lipmotion::align
