/*
 * liblipmotion: lipmotion's C interface, for engines and tools that drive a face from speech.
 *
 * A speaker (one person's models: aligner, face model, dynamics model) is opened once; a
 * session on it turns speech into face frames as the speech comes. Speech goes in one of three
 * ways: text (spoken by eSpeak NG), timed phone labels, or 16-bit PCM audio (recognised live by
 * the speaker's aligner, as `lipmotion listen | lipmotion stream`). Frames come out as soon as
 * the dynamics model has determined them, each with its 32 face parameters, the face's points, a
 * Rhubarb mouth shape, the 15 OVR visemes and ARKit's 52 blendshapes; on request its RGB image.
 * docs/LIBRARY.md shows the calls in order and how engine plugins use them.
 *
 * C99. Build with `pkg-config --cflags --libs lipmotion`.
 *
 * Errors: every function that can fail returns a lipmotion_status; LIPMOTION_OK (0) is success.
 * On failure lipmotion_last_error() gives a one-line message naming the cause (and the file, when
 * a file is the cause). No C++ exception ever leaves the library; nothing is printed.
 *
 * Ownership: the library owns everything it hands out (speakers, sessions, frame data, names,
 * messages); the caller frees speakers and sessions with their close functions and never frees
 * the pointers inside a lipmotion_frame. Strings are UTF-8 and NUL-terminated.
 *
 * Threads: a speaker is read-only once open: any number of threads may open sessions on it at
 * once. A session is used by one thread at a time (calls on one session must not overlap); any
 * number of sessions may run at once on different threads. Speech synthesis (lipmotion_speak) is
 * serialised inside the library, since eSpeak NG is one per process. lipmotion_last_error() is
 * per thread.
 */
#ifndef LIPMOTION_LIPMOTION_H
#define LIPMOTION_LIPMOTION_H

#include <stddef.h>
#include <stdint.h>

#if defined(__GNUC__)
#define LIPMOTION_API __attribute__((visibility("default")))
#else
#define LIPMOTION_API
#endif

#ifdef __cplusplus
extern "C" {
#endif

/* The interface's version: the major number changes when a call or struct changes incompatibly
 * (it is the shared library's SONAME number). */
#define LIPMOTION_API_VERSION_MAJOR 0
#define LIPMOTION_API_VERSION_MINOR 1

typedef enum lipmotion_status {
  LIPMOTION_OK = 0,
  /* The caller's mistake: a null pointer, a value out of range, an unknown phone, voice or file
   * format, a buffer too small. Nothing changed. */
  LIPMOTION_ERROR_ARGUMENT = 1,
  /* The work failed: a missing, unreadable or inconsistent model file, eSpeak NG missing or
   * refusing the text, phones out of time order, an output file that cannot be written. */
  LIPMOTION_ERROR_FAILED = 2,
  /* The call is not allowed in the session's state: input after lipmotion_finish(), a second
   * kind of input in one session, a render before any frame was pulled. */
  LIPMOTION_ERROR_STATE = 3,
  LIPMOTION_ERROR_OUT_OF_MEMORY = 4,
  /* An unexpected failure inside the library (a bug); the message says what. */
  LIPMOTION_ERROR_INTERNAL = 5
} lipmotion_status;

/* The message of the last call on this thread that failed ("" when none has). Owned by the
 * library; valid until the next failing call on this thread. */
LIPMOTION_API const char* lipmotion_last_error(void);

/* The library's version ("0.1.0"), the same as `lipmotion --version`. */
LIPMOTION_API const char* lipmotion_version(void);

/* ---- Speakers ---------------------------------------------------------------------------- */

typedef struct lipmotion_speaker lipmotion_speaker;

/* Opens the speaker folder `folder` (speaker.json, or aligner.hmm, face.aam, dpds.json … in it:
 * docs/SPEAKERS.md) and loads its models. `folder` NULL or "": the LIPMOTION_SPEAKER environment
 * variable when set, else the installed default speaker (<prefix>/share/lipmotion/speakers/default
 * beside the library's own <prefix>/lib). On success *speaker is the new speaker; on failure it
 * is NULL. LIPMOTION_ERROR_FAILED when the folder is no speaker or a model cannot be read. */
LIPMOTION_API lipmotion_status lipmotion_speaker_open(const char* folder, lipmotion_speaker** speaker);

/* Frees the speaker. Every session opened on it must be closed first. NULL is ignored. */
LIPMOTION_API void lipmotion_speaker_close(lipmotion_speaker* speaker);

/* The speaker folder in use (owned by the speaker). */
LIPMOTION_API const char* lipmotion_speaker_folder(const lipmotion_speaker* speaker);
/* Face parameters per frame (32 for the shipped speaker). */
LIPMOTION_API int lipmotion_speaker_parameter_count(const lipmotion_speaker* speaker);
/* Points of the face per frame (23 or 68). */
LIPMOTION_API int lipmotion_speaker_point_count(const lipmotion_speaker* speaker);
/* The size in pixels of a rendered frame (the speaker's video frame). */
LIPMOTION_API void lipmotion_speaker_image_size(const lipmotion_speaker* speaker, int* width, int* height);

/* ---- Sessions ---------------------------------------------------------------------------- */

typedef struct lipmotion_session_options {
  int fps_numerator;   /* frame rate numerator, default 25 */
  int fps_denominator; /* frame rate denominator, default 1 (30000/1001 for NTSC) */
  int plain;           /* 0 (default): the motion-filtered path; 1: the paper's plain path */
  const char* voice;   /* eSpeak NG voice for lipmotion_speak(); NULL: "en-us" */
  int speech_rate;     /* words per minute for lipmotion_speak(), 80 to 450; 0: 175 */
} lipmotion_session_options;

/* Fills `options` with the defaults above. */
LIPMOTION_API void lipmotion_session_options_init(lipmotion_session_options* options);

typedef struct lipmotion_session lipmotion_session;

/* A new session on `speaker` (which must outlive it). `options` NULL: the defaults. On failure
 * *session is NULL. LIPMOTION_ERROR_ARGUMENT for a frame rate outside (0, 1000] fps, an unknown
 * voice or a speech rate out of range. */
LIPMOTION_API lipmotion_status lipmotion_session_open(const lipmotion_speaker* speaker,
                                                      const lipmotion_session_options* options,
                                                      lipmotion_session** session);

/* Frees the session. NULL is ignored. */
LIPMOTION_API void lipmotion_session_close(lipmotion_session* session);

/* ---- Speech in --------------------------------------------------------------------------
 * A session takes one kind of input (the first call chooses it): text, phones or PCM. Frames
 * can be pulled between calls; lipmotion_finish() ends the input and releases the last frames. */

/* Speaks `text` with eSpeak NG and feeds its phones to the session; the speech's samples are
 * kept (lipmotion_speech_audio()). Further calls continue where the previous speech ended.
 * LIPMOTION_ERROR_ARGUMENT for blank text; LIPMOTION_ERROR_FAILED when eSpeak NG fails. */
LIPMOTION_API lipmotion_status lipmotion_speak(lipmotion_session* session, const char* text);

/* The samples lipmotion_speak() has synthesised so far (16-bit mono at *sample_rate Hz), their
 * count returned. *samples points into the session: valid until the next call on it. */
LIPMOTION_API size_t lipmotion_speech_audio(const lipmotion_session* session, const int16_t** samples,
                                            int* sample_rate);

/* A timed phone: seconds from the start of the input, and its label in lipmotion's 41-phone set
 * (CMU phones without stress, "SIL" for silence, case-insensitive: docs/PHONES.md). */
typedef struct lipmotion_phone {
  double start;
  double end;
  const char* phone;
} lipmotion_phone;

/* Feeds `count` phones, in time order (each starting at or after the previous end; a gap leaves
 * frames without a phone, which is an error). LIPMOTION_ERROR_ARGUMENT for an unknown label;
 * LIPMOTION_ERROR_FAILED for phones out of order or a gap. */
LIPMOTION_API lipmotion_status lipmotion_push_phones(lipmotion_session* session, const lipmotion_phone* phones,
                                                     size_t count);

/* Feeds `count` samples of 16-bit mono PCM at `sample_rate` Hz (8000 to 384000; resampled to the
 * aligner's 16 kHz when different; every call of a session at the same rate), in chunks of any
 * size as they arrive. The speaker's aligner recognises the phones live; their frames follow. */
LIPMOTION_API lipmotion_status lipmotion_push_pcm(lipmotion_session* session, const int16_t* samples, size_t count,
                                                  int sample_rate);

/* The end of the input: every remaining frame becomes ready. No input may follow. */
LIPMOTION_API lipmotion_status lipmotion_finish(lipmotion_session* session);

/* ---- Frames out -------------------------------------------------------------------------- */

#define LIPMOTION_VISEME_COUNT 15
#define LIPMOTION_BLENDSHAPE_COUNT 52

/* One frame. Every pointer is owned by the session and valid until the next lipmotion_pull_frame()
 * or lipmotion_session_close() on it. */
typedef struct lipmotion_frame {
  int64_t index;            /* 0, 1, 2 … */
  double time;              /* the frame's start, seconds: index / fps */
  const char* phone;        /* the phone that covers most of the frame ("SIL", "AA" …) */
  const double* parameters; /* parameter_count face parameters (the speaker's AAM) */
  int parameter_count;
  const double* points; /* point_count (x, y) pairs, in pixels of the speaker's video frame */
  int point_count;
  char mouth_shape;          /* Rhubarb Lip Sync's shape: 'A' … 'H', or 'X' (silence) */
  const double* visemes;     /* LIPMOTION_VISEME_COUNT weights summing to 1 (names: lipmotion_viseme_name) */
  const double* blendshapes; /* LIPMOTION_BLENDSHAPE_COUNT weights in [0, 1] (lipmotion_blendshape_name) */
} lipmotion_frame;

/* The next ready frame into *frame, and *ready = 1; *ready = 0 (and *frame untouched) when no
 * frame is ready yet. A frame is ready once the phones after it that the model needs have come. */
LIPMOTION_API lipmotion_status lipmotion_pull_frame(lipmotion_session* session, lipmotion_frame* frame, int* ready);

/* Draws the last pulled frame's face over the speaker's own video frame into `rgb`: width x height
 * pixels (lipmotion_speaker_image_size()), rows of width * 3 bytes R, G, B, top row first.
 * LIPMOTION_ERROR_ARGUMENT when `size` is below width * height * 3; LIPMOTION_ERROR_STATE before
 * the first frame. */
LIPMOTION_API lipmotion_status lipmotion_render_frame(lipmotion_session* session, uint8_t* rgb, size_t size);

/* The names of the visemes ("sil", "PP" … "ou") and blendshapes ("JawOpen" …, in the column order
 * of Live Link Face's CSV), or NULL for an index out of range. Static strings. */
LIPMOTION_API const char* lipmotion_viseme_name(int index);
LIPMOTION_API const char* lipmotion_blendshape_name(int index);

/* ---- Files ------------------------------------------------------------------------------- */

typedef enum lipmotion_export_kind {
  LIPMOTION_EXPORT_CUES = 0,        /* Rhubarb mouth cues: .tsv .json .xml .dat (Moho) */
  LIPMOTION_EXPORT_VISEMES = 1,     /* OVR visemes: .csv .json */
  LIPMOTION_EXPORT_BLENDSHAPES = 2, /* ARKit blendshapes: .csv (Live Link Face) .json */
  LIPMOTION_EXPORT_LANDMARKS = 3    /* the face's points: .csv */
} lipmotion_export_kind;

/* Writes every frame pulled so far to `path` (atomically) in the format its extension names, as
 * `lipmotion animate --cues/--visemes/--blendshapes/--landmarks-out` writes it (docs/EXPORTS.md).
 * The cues' shapes are chosen over the whole clip (a bilabial closure shows as A wherever its
 * mouth is most closed), so they may differ from the frames' live mouth_shape; they end at the
 * end of the input. LIPMOTION_ERROR_ARGUMENT for an unknown extension; LIPMOTION_ERROR_STATE
 * before any frame. */
LIPMOTION_API lipmotion_status lipmotion_export(lipmotion_session* session, lipmotion_export_kind kind,
                                                const char* path);

#ifdef __cplusplus
}
#endif

#endif /* LIPMOTION_LIPMOTION_H */
