// eSpeak NG, loaded when first needed (dlopen) instead of when the program starts: libespeak-ng
// and the 30-odd libraries it pulls in (PulseAudio, ALSA, D-Bus …) cost every lipmotion command
// about 10 ms of start-up, and most commands never speak (docs/PERFORMANCE.md, "Aligner", speed).
#pragma once

#include <espeak-ng/espeak_ng.h>
#include <espeak-ng/speak_lib.h>

namespace lipmotion::synth {

// The eSpeak NG functions lipmotion calls, by their C names without the prefix.
struct EspeakLibrary {
  decltype(&espeak_ng_InitializePath) ng_InitializePath = nullptr;
  decltype(&espeak_ng_Initialize) ng_Initialize = nullptr;
  decltype(&espeak_ng_ClearErrorContext) ng_ClearErrorContext = nullptr;
  decltype(&espeak_ng_GetStatusCodeMessage) ng_GetStatusCodeMessage = nullptr;
  decltype(&espeak_ng_SetVoiceByName) ng_SetVoiceByName = nullptr;
  decltype(&espeak_ng_SetVoiceByProperties) ng_SetVoiceByProperties = nullptr;
  decltype(&espeak_ng_SetParameter) ng_SetParameter = nullptr;
  decltype(&espeak_ng_Synthesize) ng_Synthesize = nullptr;
  decltype(&espeak_Initialize) Initialize = nullptr;
  decltype(&espeak_SetSynthCallback) SetSynthCallback = nullptr;
  decltype(&espeak_ListVoices) ListVoices = nullptr;
  decltype(&espeak_TextToPhonemes) TextToPhonemes = nullptr;
};

// libespeak-ng.so.1, loaded on the first call (thread-safe). Error naming the library when it
// or one of the functions is missing; the next call tries again.
const EspeakLibrary& espeak_library();

}  // namespace lipmotion::synth
