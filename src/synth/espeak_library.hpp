// eSpeak NG, loaded when first needed (dlopen) instead of when the program starts: libespeak-ng
// and the libraries it pulls in (PulseAudio, ALSA, D-Bus …) would slow every command's start, and
// most commands never speak (docs/experiments/aligner.md, "Training within the reference times").
#pragma once

#include <espeak-ng/espeak_ng.h>
#include <espeak-ng/speak_lib.h>

namespace lipmotion::synth {

// The eSpeak NG functions lipmotion calls: X(C name, member of EspeakLibrary), listed once for
// the declarations and the lookups.
#define LIPMOTION_ESPEAK_FUNCTIONS(X)                        \
  X(espeak_ng_InitializePath, ng_InitializePath)             \
  X(espeak_ng_Initialize, ng_Initialize)                     \
  X(espeak_ng_ClearErrorContext, ng_ClearErrorContext)       \
  X(espeak_ng_GetStatusCodeMessage, ng_GetStatusCodeMessage) \
  X(espeak_ng_SetVoiceByName, ng_SetVoiceByName)             \
  X(espeak_ng_SetVoiceByProperties, ng_SetVoiceByProperties) \
  X(espeak_ng_SetParameter, ng_SetParameter)                 \
  X(espeak_ng_Synthesize, ng_Synthesize)                     \
  X(espeak_Initialize, Initialize)                           \
  X(espeak_SetSynthCallback, SetSynthCallback)               \
  X(espeak_ListVoices, ListVoices)                           \
  X(espeak_TextToPhonemes, TextToPhonemes)

// The functions, by their C names without the prefix.
struct EspeakLibrary {
#define LIPMOTION_ESPEAK_MEMBER(c_name, member) decltype(&c_name) member = nullptr;
  LIPMOTION_ESPEAK_FUNCTIONS(LIPMOTION_ESPEAK_MEMBER)
#undef LIPMOTION_ESPEAK_MEMBER
};

// libespeak-ng.so.1, loaded on the first call (thread-safe). Error naming the library when it
// or one of the functions is missing; the next call tries again.
const EspeakLibrary& espeak_library();

}  // namespace lipmotion::synth
