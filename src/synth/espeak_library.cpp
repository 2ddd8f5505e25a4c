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
#define LIPMOTION_ESPEAK_RESOLVE(c_name, member) resolve(handle, #c_name, library.member);
  LIPMOTION_ESPEAK_FUNCTIONS(LIPMOTION_ESPEAK_RESOLVE)
#undef LIPMOTION_ESPEAK_RESOLVE
  return library;
}

}  // namespace

const EspeakLibrary& espeak_library() {
  static const EspeakLibrary library = load();
  return library;
}

}  // namespace lipmotion::synth
