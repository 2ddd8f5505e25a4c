// The C interface (include/lipmotion/lipmotion.h) over the library stages: every call runs the
// stages' own code (synth's speech, align's live recogniser, dynamics' frame streams, export's
// mouth mappings and writers, face's renderer) and turns whatever they throw into a status and
// the thread's last message, so that no exception crosses into C.
#include "lipmotion/lipmotion.h"

#include <dlfcn.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <mutex>
#include <new>
#include <optional>
#include <string>
#include <vector>

#include "capi/session.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "core/speaker_locator.hpp"
#include "export/mouth_mapping.hpp"

namespace fs = std::filesystem;
using namespace lipmotion;

namespace {

thread_local std::string last_error;

lipmotion_status fail(lipmotion_status status, const std::string& message) noexcept {
  try {
    last_error = message;
  } catch (...) {
    last_error.clear();  // no memory for the message: the status alone
  }
  return status;
}

// Runs `work`, mapping every exception to its status. The outer catch takes a failure to even
// describe the failure (no memory left for the message).
template <typename Work>
lipmotion_status guarded(Work&& work) noexcept {
  try {
    try {
      work();
      return LIPMOTION_OK;
    } catch (const capi::StateError& e) {
      return fail(LIPMOTION_ERROR_STATE, describe(e));
    } catch (const Error& e) {
      return fail(is_usage_error(e) ? LIPMOTION_ERROR_ARGUMENT : LIPMOTION_ERROR_FAILED, describe(e));
    } catch (const std::bad_alloc&) {
      return fail(LIPMOTION_ERROR_OUT_OF_MEMORY, "out of memory");
    } catch (const std::exception& e) {
      return fail(LIPMOTION_ERROR_INTERNAL, describe(e));
    } catch (...) {
      return fail(LIPMOTION_ERROR_INTERNAL, "unexpected failure");
    }
  } catch (...) {
    last_error.clear();
    return LIPMOTION_ERROR_OUT_OF_MEMORY;
  }
}

void require(bool condition, const char* what) {
  if (!condition) throw UsageError(what);
}

// The library prints nothing: its messages are the statuses and lipmotion_last_error().
void silence_messages() {
  static std::once_flag once;
  std::call_once(once, [] { set_verbosity(Verbosity::quiet); });
}

// The installed default speaker beside this library: <prefix>/<libdir>/liblipmotion.so ->
// <prefix>/<datadir>/lipmotion/speakers/default.
std::optional<fs::path> speaker_beside_library() {
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&lipmotion_speaker_open), &info) == 0 || info.dli_fname == nullptr)
    return std::nullopt;
  std::error_code error;
  const fs::path library = fs::canonical(info.dli_fname, error);
  if (error) return std::nullopt;
  const fs::path speaker = library.parent_path() / LIPMOTION_LIBDIR_TO_DATADIR / "lipmotion" / "speakers" / "default";
  if (!fs::is_directory(speaker, error)) return std::nullopt;
  return speaker.lexically_normal();
}

fs::path default_speaker() {
  const char* env = std::getenv(kSpeakerEnvironmentVariable.data());
  if (env == nullptr || *env == '\0') {
    if (const auto beside = speaker_beside_library()) return find_speaker(*beside);
  }
  return find_speaker({});
}

}  // namespace

struct lipmotion_speaker {
  explicit lipmotion_speaker(const fs::path& folder) : models(folder) {}
  capi::SpeakerModels models;
};

struct lipmotion_session {
  explicit lipmotion_session(const capi::SpeakerModels& models, const capi::SessionOptions& options)
      : session(models, options) {}
  capi::Session session;
};

extern "C" {

const char* lipmotion_last_error(void) { return last_error.c_str(); }

const char* lipmotion_version(void) { return LIPMOTION_VERSION; }

lipmotion_status lipmotion_speaker_open(const char* folder, lipmotion_speaker** speaker) {
  if (speaker == nullptr) return fail(LIPMOTION_ERROR_ARGUMENT, "lipmotion_speaker_open: speaker is NULL");
  *speaker = nullptr;
  return guarded([&] {
    silence_messages();
    const fs::path where = folder == nullptr || *folder == '\0' ? default_speaker() : find_speaker(folder);
    *speaker = new lipmotion_speaker(where);
  });
}

void lipmotion_speaker_close(lipmotion_speaker* speaker) { delete speaker; }

const char* lipmotion_speaker_folder(const lipmotion_speaker* speaker) {
  return speaker == nullptr ? "" : speaker->models.folder_text.c_str();
}

int lipmotion_speaker_parameter_count(const lipmotion_speaker* speaker) {
  return speaker == nullptr ? 0 : static_cast<int>(speaker->models.face.parameter_count());
}

int lipmotion_speaker_point_count(const lipmotion_speaker* speaker) {
  return speaker == nullptr ? 0 : static_cast<int>(speaker->models.face.point_total());
}

void lipmotion_speaker_image_size(const lipmotion_speaker* speaker, int* width, int* height) {
  if (width != nullptr) *width = speaker == nullptr ? 0 : speaker->models.face.mean_frame.width;
  if (height != nullptr) *height = speaker == nullptr ? 0 : speaker->models.face.mean_frame.height;
}

void lipmotion_session_options_init(lipmotion_session_options* options) {
  if (options == nullptr) return;
  *options = lipmotion_session_options{25, 1, 0, nullptr, 0};
}

lipmotion_status lipmotion_session_open(const lipmotion_speaker* speaker, const lipmotion_session_options* options,
                                        lipmotion_session** session) {
  if (session == nullptr) return fail(LIPMOTION_ERROR_ARGUMENT, "lipmotion_session_open: session is NULL");
  *session = nullptr;
  return guarded([&] {
    require(speaker != nullptr, "lipmotion_session_open: speaker is NULL");
    lipmotion_session_options given;
    lipmotion_session_options_init(&given);
    if (options != nullptr) given = *options;
    capi::SessionOptions chosen;
    require(
        given.fps_numerator > 0 && given.fps_denominator > 0 && given.fps_numerator <= 1000LL * given.fps_denominator,
        "the frame rate must be a positive fraction of at most 1000 fps");
    chosen.fps = FrameRate{given.fps_numerator, given.fps_denominator};
    chosen.generation = given.plain != 0 ? dynamics::Generation::plain : dynamics::Generation::motion_filtered;
    if (given.voice != nullptr) chosen.speech.voice = given.voice;
    if (given.speech_rate != 0) chosen.speech.rate = given.speech_rate;
    chosen.speech.validate();
    *session = new lipmotion_session(speaker->models, chosen);
  });
}

void lipmotion_session_close(lipmotion_session* session) { delete session; }

lipmotion_status lipmotion_speak(lipmotion_session* session, const char* text) {
  return guarded([&] {
    require(session != nullptr && text != nullptr, "lipmotion_speak: session or text is NULL");
    session->session.speak(text);
  });
}

size_t lipmotion_speech_audio(const lipmotion_session* session, const int16_t** samples, int* sample_rate) {
  if (session == nullptr) return 0;
  const std::vector<std::int16_t>& audio = session->session.speech_samples();
  if (samples != nullptr) *samples = audio.data();
  if (sample_rate != nullptr) *sample_rate = session->session.speech_sample_rate();
  return audio.size();
}

lipmotion_status lipmotion_push_phones(lipmotion_session* session, const lipmotion_phone* phones, size_t count) {
  return guarded([&] {
    require(session != nullptr && (phones != nullptr || count == 0),
            "lipmotion_push_phones: session or phones is NULL");
    std::vector<phonetics::PhoneInterval> intervals;
    intervals.reserve(count);
    for (size_t i = 0; i < count; ++i) {
      require(phones[i].phone != nullptr, "lipmotion_push_phones: a phone's label is NULL");
      const auto phone = phonetics::find_phone(phones[i].phone);
      if (!phone || *phone == phonetics::kNoPhone)
        throw UsageError(std::string("unknown phone label '") + phones[i].phone + "'");
      intervals.push_back(phonetics::PhoneInterval{*phone, phones[i].start, phones[i].end});
    }
    session->session.push_phones(intervals);
  });
}

lipmotion_status lipmotion_push_pcm(lipmotion_session* session, const int16_t* samples, size_t count, int sample_rate) {
  return guarded([&] {
    require(session != nullptr && (samples != nullptr || count == 0), "lipmotion_push_pcm: session or samples is NULL");
    session->session.push_pcm({samples, count}, sample_rate);
  });
}

lipmotion_status lipmotion_finish(lipmotion_session* session) {
  return guarded([&] {
    require(session != nullptr, "lipmotion_finish: session is NULL");
    session->session.finish();
  });
}

lipmotion_status lipmotion_pull_frame(lipmotion_session* session, lipmotion_frame* frame, int* ready) {
  return guarded([&] {
    require(session != nullptr && frame != nullptr && ready != nullptr, "lipmotion_pull_frame: an argument is NULL");
    *ready = 0;
    const capi::Frame* next = session->session.pull();
    if (next == nullptr) return;
    frame->index = next->index;
    frame->time = next->time;
    frame->phone = next->phone_name;
    frame->parameters = next->parameters.data();
    frame->parameter_count = static_cast<int>(next->parameters.size());
    frame->points = next->points.data();
    frame->point_count = static_cast<int>(next->points.size() / 2);
    frame->mouth_shape = next->mouth_shape;
    frame->visemes = next->visemes.data();
    frame->blendshapes = next->blendshapes.data();
    *ready = 1;
  });
}

lipmotion_status lipmotion_render_frame(lipmotion_session* session, uint8_t* rgb, size_t size) {
  return guarded([&] {
    require(session != nullptr && rgb != nullptr, "lipmotion_render_frame: session or rgb is NULL");
    session->session.render({rgb, size});
  });
}

const char* lipmotion_viseme_name(int index) {
  if (index < 0 || index >= LIPMOTION_VISEME_COUNT) return nullptr;
  return exports::kVisemeNames[static_cast<std::size_t>(index)].data();
}

const char* lipmotion_blendshape_name(int index) {
  if (index < 0 || index >= LIPMOTION_BLENDSHAPE_COUNT) return nullptr;
  return exports::kBlendshapeNames[static_cast<std::size_t>(index)].data();
}

lipmotion_status lipmotion_export(lipmotion_session* session, lipmotion_export_kind kind, const char* path) {
  return guarded([&] {
    require(session != nullptr && path != nullptr && *path != '\0',
            "lipmotion_export: session or path is NULL or empty");
    exports::ExportRequest request;
    switch (kind) {
      case LIPMOTION_EXPORT_CUES:
        request.cues = path;
        break;
      case LIPMOTION_EXPORT_VISEMES:
        request.visemes = path;
        break;
      case LIPMOTION_EXPORT_BLENDSHAPES:
        request.blendshapes = path;
        break;
      case LIPMOTION_EXPORT_LANDMARKS:
        request.landmarks = path;
        break;
      default:
        throw UsageError("lipmotion_export: unknown export kind");
    }
    session->session.write_export(request);
  });
}

}  // extern "C"
