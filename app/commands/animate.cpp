// lipmotion animate (--text "…" | --audio MEDIA [--text "…" | --transcript F | --alignment F])
// [-o OUT.mp4] [--track-out OUT.track.csv] …: speech to face parameters to video with the sound,
// in one command.
#include <memory>
#include <string>

#include "align_options.hpp"
#include "command.hpp"
#include "core/frame_rate.hpp"
#include "core/log.hpp"
#include "export_options.hpp"
#include "generation_option.hpp"
#include "max_duration_option.hpp"
#include "speaker_option.hpp"
#include "synth/animate.hpp"

namespace lipmotion::cli {
namespace {

Runner setup(CLI::App& app) {
  auto options = std::make_shared<synth::AnimateOptions>();
  auto fps = std::make_shared<std::string>("25");
  app.footer(
      "Text: eSpeak NG speaks it; its phoneme events are the alignment. Audio (--audio): the speaker's aligner\n"
      "aligns the words given by --text or --transcript to it, or recognises its phones when no words are given,\n"
      "or --alignment gives its phones. Each video frame takes the phone that covers most of it\n"
      "(docs/FORMATS.md#frame-labelling-by-voting) and the dynamics model generates the face frame by frame\n"
      "(dpds, slds, hmm, arhmm at once; brand after its lookahead). The video draws the face model over its\n"
      "mean frame, with the speech as its sound track: frame k shows time k/fps, and t = 0 is the first sample\n"
      "of the audio (docs/ANIMATE.md).");
  auto* text = app.add_option("--text", options->text,
                              "What to say (in the voice's language); with --audio, the words spoken in it");
  auto* text_file =
      app.add_option("--text-file", options->text_file, "Read the text to say from this UTF-8 file instead");
  auto* audio = app.add_option("--audio", options->audio,
                               "Animate this recorded speech instead (any audio or video file FFmpeg reads)");
  auto* transcript = app.add_option("--transcript", options->transcript,
                                    "With --audio: its words (.txt, or an alignment's words: .align …)");
  app.add_option("--alignment", options->alignment,
                 "With --audio: its phones' times (.json .lab .TextGrid): no aligner");
  app.add_option("--aligner", options->aligner, "With --audio: aligner model (default: the speaker's)");
  add_pronunciation_options(app, options->pronunciation, "With --audio");
  add_align_options(app, options->align, "With --audio and words");
  add_speaker_option(app, options->speaker);
  app.add_option("--model", options->model,
                 "Dynamics model: a file from lipmotion train, or a kind (dpds, slds …) of the speaker's (default: the "
                 "speaker's)");
  app.add_option(
      "--aam", options->aam,
      "Face model for the video, and whose mouth shapes map another language's phonemes (default: the speaker's)");
  app.add_option("--fps", *fps, "Frame rate of the track and video (25, 30000/1001 …)")->capture_default_str();
  app.add_option("-o,--output", options->video_output, "The video with sound (.mp4, or any container FFmpeg writes)");
  app.add_option(
      "--track-out", options->track_output,
      "The face parameters, one row per frame (*.track.csv; - for standard output, a row flushed per frame)");
  app.add_option("--alignment-out", options->alignment_output, "The words' and phones' times (.json, .lab, .TextGrid)");
  auto* audio_out =
      app.add_option("--audio-out", options->audio_output, "The synthesised speech alone (.wav, 22050 Hz)");
  auto* voice =
      app.add_option(
             "--voice", options->speech.voice,
             "eSpeak NG voice (en-us, en-gb, en-us+f3; fr, de, es … with a warning: the face was learnt on English)")
          ->capture_default_str();
  auto* rate = app.add_option("--rate", options->speech.rate, "Speaking rate in words per minute (80 to 450)")
                   ->capture_default_str();
  add_generation_option(app, options->generation);
  auto* no_audio_conditioning = app.add_flag(
      "--no-audio-conditioning", options->no_audio_conditioning,
      "With --audio: leave out the model's audio conditioning (default: the sound corrects the face when the "
      "model learnt how, docs/DYNAMICS.md)");
  app.add_flag("--still-head", options->still_head,
               "Keep the head still (default: it moves and sways as the speaker's tracked head does, when the "
               "speaker's models hold its head motion: head_motion.json beside the face model)");
  app.add_flag("--no-blinks", options->no_blinks,
               "Keep the eyes open (default: they blink as the speaker's did, when the speaker's models hold its "
               "blinks: blinks.json beside the face model)");
  app.add_option("--crf", options->video.crf, "x264 quality: lower is better, 0 lossless")->capture_default_str();
  add_export_options(app, options->exports);
  add_max_duration_option(app, options->speech.max_duration);
  text->excludes(transcript);
  // eSpeak NG's options mean nothing for recorded speech.
  for (CLI::Option* speech_option : {text_file, audio_out, voice, rate}) audio->excludes(speech_option);
  no_audio_conditioning->needs(audio);
  return [options, fps]() {
    options->fps = FrameRate::parse(*fps);
    const synth::AnimateReport r = synth::animate(*options);
    info(
        "{} frames for {:.2f} s of speech: first frame after {:.1f} ms (aligning {:.1f} ms), all after {:.1f} ms "
        "({:.0f}x real time); video {:.2f} s",
        r.frames, r.speech_seconds, 1e3 * r.first_frame_seconds, 1e3 * r.align_seconds, 1e3 * r.all_frames_seconds,
        r.speech_seconds / r.all_frames_seconds, r.video_seconds);
  };
}

const bool registered = register_command("animate", setup);

}  // namespace
}  // namespace lipmotion::cli
