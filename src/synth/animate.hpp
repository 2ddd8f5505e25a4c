// The work behind `lipmotion animate`: speech (text spoken by eSpeak NG, or recorded audio
// aligned to its transcript, or its phones recognised) to phones, its phones to face parameters
// (a dynamical model, frame by frame as the phones arrive), and the face to video with the
// sound (the AAM). Options with their checks, and the call that does it.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include "align/tasks.hpp"
#include "core/frame_rate.hpp"
#include "dynamics/model.hpp"
#include "export/exports.hpp"
#include "media/video_writer.hpp"
#include "synth/speech.hpp"

namespace lipmotion::synth {

struct AnimateOptions {
  std::string text;                 // spoken by eSpeak NG; with `audio`, the words spoken in it
  std::filesystem::path text_file;  // instead of `text`, for eSpeak NG
  SpeechOptions speech;
  // Recorded speech instead of eSpeak NG: any file FFmpeg reads, with its words (`text` or
  // `transcript`: forced alignment), its alignment (`alignment`: used as it is), or neither
  // (phone recognition). The video's sound is this audio.
  std::filesystem::path audio;
  std::filesystem::path transcript;  // .txt, or an alignment file's words (.align, .json …)
  std::filesystem::path alignment;   // .json, .lab, .TextGrid or .align of `audio`
  // The models: each one given as a file, or else the speaker's (core/speaker_locator.hpp).
  std::filesystem::path speaker;  // the speaker folder; empty: the default speaker
  std::filesystem::path aligner;  // aligner model
  // The words' pronunciations for the aligner, as `align` finds them: CMUdict and the lexicons,
  // eSpeak NG guessing the rest unless `guess` is cleared (--strict-lexicon).
  align::PronunciationOptions pronunciation{{}, [](std::string_view word) { return guess_pronunciation(word); }};
  align::AlignOptions align;    // the aligner's checks and word boundaries, as `align` takes them
  std::filesystem::path model;  // DynamicsModel JSON (lipmotion train), or a kind name
  std::filesystem::path aam;    // face model for the video, and for the mouth shapes of text spoken (face_phones.hpp)
  FrameRate fps{25, 1};
  std::filesystem::path video_output;      // -o OUT.mp4 (or any container FFmpeg writes)
  std::filesystem::path track_output;      // --track-out OUT.track.csv, or "-": standard output,
                                           // each row flushed as soon as its frame is made
  std::filesystem::path alignment_output;  // --alignment-out (.json, .lab, .TextGrid)
  std::filesystem::path audio_output;      // --audio-out OUT.wav
  media::VideoWriterOptions video;
  // The video's head stays still even when the speaker's models hold a head motion
  // (head_motion.json beside the face model, face/head_motion.hpp).
  bool still_head = false;
  // The video's eyes stay open even when the speaker's models hold its blinks (blinks.json beside
  // the face model, face/blink_model.hpp).
  bool no_blinks = false;
  // The model's motion-filtered path, or the paper's plain one.
  dynamics::Generation generation = dynamics::Generation::motion_filtered;
  // Recorded speech only: the model's audio conditioning is not applied even when it has one
  // (dynamics/audio_conditioning.hpp). eSpeak's voice never gets it: it is not the speaker's.
  bool no_audio_conditioning = false;
  exports::ExportRequest exports;  // --cues, --visemes, --blendshapes, --landmarks-out
  bool track_to_stdout() const { return track_output == "-"; }
  bool from_audio() const { return !audio.empty(); }
  // UsageError: no text or both forms, no output, outputs sharing a path, unknown formats, a
  // frame rate outside (0, 1000], bad speech or video options; with audio, a text file, an
  // alignment together with words, or --audio-out; without it, a transcript, alignment, aligner,
  // lexicon or aligner option.
  void validate() const;
};

struct AnimateReport {
  double speech_seconds = 0.0;  // length of the speech
  std::size_t frames = 0;
  // Wall-clock seconds from the start of synthesis (or of the audio's alignment) to the first
  // face frame and to the last (speech -> frames, before any video encoding): the real-time
  // figures of the streaming path.
  double align_seconds = 0.0;  // of those, aligning or recognising the audio
  double first_frame_seconds = 0.0;
  double all_frames_seconds = 0.0;
  double video_seconds = 0.0;  // encoding the video, when asked for
};

// Every output written atomically; a failure leaves none of them. Never writes over an input.
AnimateReport animate(const AnimateOptions& options);

}  // namespace lipmotion::synth
