#include "synth/espeak_library.hpp"

#include <dlfcn.h>

#include <string>

#include "core/error.hpp"

namespace lipmotion::synth {
namespace {

constexpr const char* kLibrary = "libespeak-ng.so.1";

template <class Function>
void resolve(void* handle, const char* name, Function& function) {
  function = reinterpret_cast<Function>(dlsym(handle, name));
  if (function == nullptr) throw Error(std::string("eSpeak NG has no function ") + name, kLibrary);
}

EspeakLibrary load() {
  void* handle = dlopen(kLibrary, RTLD_NOW | RTLD_LOCAL);
  if (handle == nullptr) {
    const char* cause = dlerror();
    throw Error(std::string("eSpeak NG cannot be loaded (") + (cause != nullptr ? cause : "unknown cause") +
                    "): install the libespeak-ng1 package",
                kLibrary);
  }
  // Never closed: eSpeak keeps its state in the library's globals for the whole run.
  EspeakLibrary library;
  resolve(handle, "espeak_ng_InitializePath", library.ng_InitializePath);
  resolve(handle, "espeak_ng_Initialize", library.ng_Initialize);
  resolve(handle, "espeak_ng_ClearErrorContext", library.ng_ClearErrorContext);
  resolve(handle, "espeak_ng_GetStatusCodeMessage", library.ng_GetStatusCodeMessage);
  resolve(handle, "espeak_ng_SetVoiceByName", library.ng_SetVoiceByName);
  resolve(handle, "espeak_ng_SetVoiceByProperties", library.ng_SetVoiceByProperties);
  resolve(handle, "espeak_ng_SetParameter", library.ng_SetParameter);
  resolve(handle, "espeak_ng_Synthesize", library.ng_Synthesize);
  resolve(handle, "espeak_Initialize", library.Initialize);
  resolve(handle, "espeak_SetSynthCallback", library.SetSynthCallback);
  resolve(handle, "espeak_ListVoices", library.ListVoices);
  resolve(handle, "espeak_TextToPhonemes", library.TextToPhonemes);
  return library;
}

}  // namespace

const EspeakLibrary& espeak_library() {
  static const EspeakLibrary library = load();
  return library;
}

}  // namespace lipmotion::synth
