// The work behind `lipmotion animate`: text to speech (eSpeak NG), its phones to face parameters
// (a dynamical model, frame by frame as the phones arrive), and the face to video with the
// sound (the AAM). Options with their checks, and the call that does it.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>

#include "core/frame_rate.hpp"
#include "media/video_writer.hpp"
#include "synth/speech.hpp"

namespace lipmotion::synth {

// Shipped models, used when no --model / --aam is given (relative to the working folder).
std::filesystem::path default_dynamics_model_path();  // models/grid_s1/dpds.json
std::filesystem::path default_face_model_path();      // models/grid_s1/face.aam

struct AnimateOptions {
  std::string text;                  // spoken by eSpeak NG
  std::filesystem::path text_file;   // instead of `text`
  SpeechOptions speech;
  std::filesystem::path model;       // DynamicsModel JSON (lipmotion train); default above
  std::filesystem::path aam;         // face model for the video; default above
  FrameRate fps{25, 1};
  std::filesystem::path video_output;      // -o OUT.mp4 (or any container FFmpeg writes)
  std::filesystem::path track_output;      // --track-out OUT.track.csv, or "-": standard output,
                                           // each row flushed as soon as its frame is made
  std::filesystem::path alignment_output;  // --alignment-out (.json, .lab, .TextGrid)
  std::filesystem::path audio_output;      // --audio-out OUT.wav
  VideoWriterOptions video;
  bool track_to_stdout() const { return track_output == "-"; }
  // UsageError: no text or both forms, no output, outputs sharing a path, unknown formats, a
  // frame rate outside (0, 1000], bad speech or video options.
  void validate() const;
};

struct AnimateReport {
  double speech_seconds = 0.0;  // length of the speech
  std::size_t frames = 0;
  // Wall-clock seconds from the start of synthesis to the first face frame and to the last
  // (text -> frames, before any video encoding): the real-time figures of the streaming path.
  double first_frame_seconds = 0.0;
  double all_frames_seconds = 0.0;
  double video_seconds = 0.0;   // encoding the video, when asked for
};

// Every output written atomically; a failure leaves none of them. Never writes over an input.
AnimateReport animate(const AnimateOptions& options);

}  // namespace lipmotion::synth
