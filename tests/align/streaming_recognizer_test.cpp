// Live phone recognition against `recognize`: no allocation per frame once running, offline
// recognition when given the offline features and an unbounded lag, pauses and digital silence
// written as they are decided, the score check.
#include <algorithm>
#include <cmath>
#include <cstdlib>

#include <gtest/gtest.h>

#include "align/aligner.hpp"
#include "align/features.hpp"
#include "align/streaming_recognizer.hpp"
#include "align/tasks.hpp"
#include "allocation_count.hpp"
#include "core/error.hpp"
#include "sample_clip.hpp"

namespace lipmotion::align {
namespace {

using testing::clip_samples;

TEST(StreamingRecognizer, AllocatesNothingPerFrameOnceRunning) {
  const LoadedModel shipped = load_model(testing::shipped_model_file("aligner.hmm"));
  StreamingRecognizer recognizer(shipped.model, shipped.features, {});
  // The clip, 0.5 s of digital silence, the clip again.
  std::vector<float> samples = clip_samples();
  samples.insert(samples.end(), 8000, 0.0f);
  samples.insert(samples.end(), clip_samples().begin(), clip_samples().end());
  std::vector<LivePhone> phones;
  phones.reserve(256);
  std::size_t at = 0;
  const auto feed = [&](std::size_t until) {
    for (; at + 160 <= until; at += 160) recognizer.push({samples.data() + at, 160}, phones);
  };
  feed(16000);  // 1 s: every buffer at its working size
  const long before = testing::allocations_so_far();
  feed(samples.size());
  EXPECT_EQ(testing::allocations_so_far() - before, 0)
      << "allocations while recognising " << (samples.size() - 16000) / 16000.0 << " s";
  EXPECT_GT(phones.size(), 10u);
  recognizer.finish(phones);
  EXPECT_EQ(phones.back().phone.phone, phonetics::kSilence);
}

TEST(StreamingRecognizer, WithoutTheCausalMeanAndLagItIsOfflineRecognition) {
  // The shipped model's features without _Z: then the live features are the offline ones (up to
  // rounding in the deltas), and with an unbounded lag every phone and time must be offline
  // recognition's.
  LoadedModel shipped = load_model(testing::shipped_model_file("aligner.hmm"));
  audio::MfccOptions features = shipped.features;
  features.target_kind = audio::ParameterKind::parse("MFCC_E_D_A");
  StreamingRecognizerOptions options;
  options.max_lag_frames = 30000;
  for (const std::string id : {"bbie9s", "lbbk6p"}) {
    const media::AudioClip clip = media::decode_audio(testing::sample_video(id), 16000);
    StreamingRecognizer recognizer(shipped.model, features, options);
    std::vector<LivePhone> live;
    for (std::size_t at = 0; at < clip.samples.size(); at += 160)
      recognizer.push({clip.samples.data() + at, std::min<std::size_t>(160, clip.samples.size() - at)}, live);
    recognizer.finish(live);
    const Utterance utterance{audio::compute_mfcc(clip, features), features.target_rate * 1e-7, clip.duration(), {}};
    const phonetics::Alignment offline = Aligner(shipped.model).recognize(utterance);
    ASSERT_EQ(live.size(), offline.phones.size()) << id;
    for (std::size_t i = 0; i < live.size(); ++i) {
      EXPECT_EQ(live[i].phone.phone, offline.phones[i].phone) << id << " " << i;
      EXPECT_NEAR(live[i].phone.start, offline.phones[i].start, 1e-9) << id << " " << i;
      EXPECT_NEAR(live[i].phone.end, offline.phones[i].end, 1e-9) << id << " " << i;
      EXPECT_LE(live[i].decided_at, clip.duration() + 1e-9);
    }
    // Most phones were decided while the audio was still coming.
    EXPECT_GT(std::count_if(live.begin(), live.end(), [](const LivePhone& p) { return !p.at_end; }), 10) << id;
  }
}

TEST(StreamingRecognizer, APauseIsWrittenInPiecesAsItIsDecided) {
  // The clip, 3 s of its own opening background, the clip again.
  const LoadedModel shipped = load_model(testing::shipped_model_file("aligner.hmm"));
  std::vector<float> samples = clip_samples();
  for (int k = 0; k < 12; ++k) samples.insert(samples.end(), clip_samples().begin(), clip_samples().begin() + 4000);
  samples.insert(samples.end(), clip_samples().begin(), clip_samples().end());
  StreamingRecognizerOptions options;
  options.max_lag_frames = 20;
  StreamingRecognizer recognizer(shipped.model, shipped.features, options);
  std::vector<LivePhone> phones;
  for (std::size_t at = 0; at < samples.size(); at += 160)
    recognizer.push({samples.data() + at, std::min<std::size_t>(160, samples.size() - at)}, phones);
  recognizer.finish(phones);
  const double pause_start = static_cast<double>(clip_samples().size()) / 16000, pause_end = pause_start + 3.0;
  int pieces = 0;
  for (std::size_t i = 0; i < phones.size(); ++i) {
    const phonetics::PhoneInterval& p = phones[i].phone;
    if (i > 0) {
      EXPECT_NEAR(p.start, phones[i - 1].phone.end, 1e-9);
    }
    if (p.phone != phonetics::kSilence || p.end < pause_start + 0.3 || p.end > pause_end - 0.3) continue;
    ++pieces;
    // Written within the lag (and the features' 65 ms) of its end, each piece at least the lag.
    EXPECT_LE(phones[i].decided_at - p.end, 0.2 + 0.065 + 1e-9) << p.start << " " << p.end;
    EXPECT_GE(p.end - p.start, 0.2 - 1e-9) << p.start << " " << p.end;
  }
  EXPECT_GE(pieces, 8) << "the pause is written as it goes, not after it";
}

const LoadedModel& shipped_model() {
  static const LoadedModel model = load_model(testing::shipped_model_file("aligner.hmm"));
  return model;
}

// Streams `samples` 10 ms at a time through `recognizer` to the end.
std::vector<LivePhone> recognise(StreamingRecognizer& recognizer, const std::vector<float>& samples) {
  std::vector<LivePhone> phones;
  for (std::size_t at = 0; at < samples.size(); at += 160)
    recognizer.push({samples.data() + at, std::min<std::size_t>(160, samples.size() - at)}, phones);
  recognizer.finish(phones);
  for (std::size_t i = 1; i < phones.size(); ++i)
    EXPECT_NEAR(phones[i].phone.start, phones[i - 1].phone.end, 1e-9) << i;
  return phones;
}
std::vector<LivePhone> recognise(const std::vector<float>& samples, const StreamingRecognizerOptions& options = {}) {
  StreamingRecognizer recognizer(shipped_model().model, shipped_model().features, options);
  return recognise(recognizer, samples);
}

std::vector<phonetics::PhoneId> speech_phones(const std::vector<LivePhone>& phones) {
  std::vector<phonetics::PhoneId> out;
  for (const LivePhone& p : phones)
    if (p.phone.phone != phonetics::kSilence) out.push_back(p.phone.phone);
  return out;
}

// `samples` with `count` zeros inserted at sample `at`.
std::vector<float> with_zeros(std::vector<float> samples, std::size_t at, std::size_t count) {
  samples.insert(samples.begin() + static_cast<std::ptrdiff_t>(at), count, 0.0f);
  return samples;
}

TEST(StreamingRecognizer, DigitalSilenceBeforeInsideOrAfterTheClipChangesNoPhone) {
  // bbie9s's speech starts at 0.34 s: zeros 1 s before it, 0.5 s into its opening silence at
  // 0.2 s, 1 s after it. Before the fix the zeros' log energy (-1e10) wrecked all three.
  const std::vector<phonetics::PhoneId> plain = speech_phones(recognise(clip_samples()));
  ASSERT_GT(plain.size(), 10u);
  const std::vector<LivePhone> before = recognise(with_zeros(clip_samples(), 0, 16000));
  EXPECT_EQ(speech_phones(before), plain);
  for (const LivePhone& p : before)
    if (p.phone.start < 1.0) {
      EXPECT_EQ(p.phone.phone, phonetics::kSilence) << p.phone.start << " " << p.phone.end;
    }
  EXPECT_EQ(speech_phones(recognise(with_zeros(clip_samples(), 3200, 8000))), plain);
  const std::vector<LivePhone> after = recognise(with_zeros(clip_samples(), clip_samples().size(), 16000));
  EXPECT_EQ(speech_phones(after), plain);
  EXPECT_NEAR(after.back().phone.end, static_cast<double>(clip_samples().size() + 16000) / 16000, 1e-9);
}

TEST(StreamingRecognizer, AMutedMicrophoneIsSilenceWrittenAsItGoes) {
  // 1 s of zeros in the middle of "nine" (at 1.5 s): after digital_gap_frames of them, silence.
  StreamingRecognizerOptions options;
  const std::vector<float> muted = with_zeros(clip_samples(), 24000, 16000);
  const double mute_start = 1.5, mute_end = 2.5;
  const std::vector<LivePhone> phones = recognise(muted, options);
  int pieces = 0;
  for (const LivePhone& p : phones) {
    // (The frames whose 25 ms window reaches the sound after the zeros have sound.)
    if (p.phone.end <= mute_start + options.digital_gap_frames * 0.01 + 0.03 || p.phone.start >= mute_end - 0.025)
      continue;
    EXPECT_EQ(p.phone.phone, phonetics::kSilence) << p.phone.start << " " << p.phone.end;
    // Written while the zeros came in, within the lag (and the features' 65 ms) of its end.
    if (p.phone.end < mute_end - 0.1) {
      ++pieces;
      EXPECT_LE(p.decided_at - p.phone.end, options.max_lag_frames * 0.01 + 0.065 + 1e-9) << p.phone.start;
    }
  }
  EXPECT_GE(pieces, 3);
  // Taken for a gap inside speech throughout, the zeros would keep the phone before them going.
  options.digital_gap_frames = 30000;
  const std::vector<LivePhone> held = recognise(muted, options);
  EXPECT_TRUE(std::any_of(held.begin(), held.end(), [](const LivePhone& p) {
    return p.phone.phone != phonetics::kSilence && p.phone.end - p.phone.start > 0.8;
  }));
}

// A 3 s frequency sweep, 100 Hz rising: no speech of anyone's, which recognize refuses.
std::vector<float> sweep() {
  std::vector<float> samples(48000);
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const double t = static_cast<double>(i) / 16000;
    samples[i] = static_cast<float>(std::round(8000.0 * std::sin(2.0 * M_PI * (100.0 * t + 1000.0 * t * t))));
  }
  return samples;
}

TEST(StreamingRecognizer, TheScoreCheckWritesSilenceForWhatTheSpeakerNeverSaid) {
  // The sweep, then the clip: refused while the sweep fills the window, phones again once the
  // clip's speech does.
  std::vector<float> samples = sweep();
  samples.insert(samples.end(), clip_samples().begin(), clip_samples().end());
  StreamingRecognizerOptions options;
  StreamingRecognizer checked(shipped_model().model, shipped_model().features, options);
  ASSERT_TRUE(checked.score_check_enabled());
  const std::vector<LivePhone> phones = recognise(checked, samples);
  // Judged once an eighth of the window (25 frames with sound) is decided, and the lag.
  const double judged = options.score_check.window_frames / 8 * 0.01 + options.max_lag_frames * 0.01;
  for (const LivePhone& p : phones)
    if (p.phone.start >= judged && p.phone.start < 3.0) {
      EXPECT_EQ(p.phone.phone, phonetics::kSilence) << p.phone.start;
    }
  EXPECT_GT(std::count_if(phones.begin(), phones.end(), [](const LivePhone& p) { return p.refused; }), 3);
  EXPECT_LT(checked.lowest_margin(), -10.0);
  EXPECT_TRUE(std::any_of(phones.begin(), phones.end(), [](const LivePhone& p) {
    return p.phone.phone != phonetics::kSilence && p.phone.start > 3.0 + 1.5;
  })) << "resumes when the speech fills the window";
  EXPECT_FALSE(checked.refusing());

  // Without the check, the sweep is phones.
  options.score_check.enabled = false;
  const std::vector<LivePhone> unchecked = recognise(samples, options);
  EXPECT_GT(std::count_if(unchecked.begin(), unchecked.end(),
                          [&](const LivePhone& p) {
                            return p.phone.phone != phonetics::kSilence && p.phone.start >= judged &&
                                   p.phone.start < 3.0;
                          }),
            2);
  EXPECT_FALSE(std::any_of(unchecked.begin(), unchecked.end(), [](const LivePhone& p) { return p.refused; }));
}

TEST(StreamingRecognizer, TheScoreCheckLeavesTheSpeakersSpeechAlone) {
  for (const std::string id : {"bbie9s", "lbbk6p", "srab1s"}) {
    const media::AudioClip clip = media::decode_audio(testing::sample_video(id), 16000);
    StreamingRecognizer checked(shipped_model().model, shipped_model().features, {});
    const std::vector<LivePhone> phones = recognise(checked, clip.samples);
    EXPECT_GT(checked.lowest_margin(), 2.0) << id;
    StreamingRecognizerOptions off;
    off.score_check.enabled = false;
    const std::vector<LivePhone> unchecked = recognise(clip.samples, off);
    ASSERT_EQ(phones.size(), unchecked.size()) << id;
    for (std::size_t i = 0; i < phones.size(); ++i) {
      EXPECT_FALSE(phones[i].refused);
      EXPECT_EQ(phones[i].phone.phone, unchecked[i].phone.phone);
      EXPECT_EQ(phones[i].phone.end, unchecked[i].phone.end);
    }
  }
  // A model without training scores has nothing to judge against: no check.
  AcousticModel unscored = shipped_model().model;
  unscored.scores = ScoreStatistics{};
  EXPECT_FALSE(StreamingRecognizer(unscored, shipped_model().features, {}).score_check_enabled());
}

TEST(StreamingRecognizer, TheDecidedPathRunsAheadOfTheWrittenPhonesAndIsWhatTheyWillSay) {
  // The clip, 1 s of its own opening background (a pause, written in pieces), the clip again.
  std::vector<float> samples = clip_samples();
  for (int k = 0; k < 4; ++k) samples.insert(samples.end(), clip_samples().begin(), clip_samples().begin() + 4000);
  samples.insert(samples.end(), clip_samples().begin(), clip_samples().end());
  StreamingRecognizerOptions options;
  options.max_lag_frames = 10;
  StreamingRecognizer recognizer(shipped_model().model, shipped_model().features, options);
  std::vector<LivePhone> phones;
  std::vector<phonetics::PhoneInterval> unwritten, seen;
  double written_lag = 0.0, decided_lag = 0.0;
  int steps = 0;
  for (std::size_t at = 0; at + 160 <= samples.size(); at += 160) {
    recognizer.push({samples.data() + at, 160}, phones);
    recognizer.decided_unwritten(unwritten);
    const double written_end = phones.empty() ? 0.0 : phones.back().phone.end;
    // The written phones and the unwritten rest cover the audio without a gap up to the decided frame.
    if (unwritten.empty()) {
      EXPECT_NEAR(written_end, recognizer.decided_seconds(), 1e-9) << at;
    } else {
      EXPECT_NEAR(unwritten.front().start, written_end, 1e-9) << at;
      EXPECT_NEAR(unwritten.back().end, recognizer.decided_seconds(), 1e-9) << at;
      for (std::size_t i = 1; i < unwritten.size(); ++i)
        EXPECT_NEAR(unwritten[i].start, unwritten[i - 1].end, 1e-9) << at;
    }
    // Never further behind the audio than the lag and the features' 65 ms.
    EXPECT_LE(recognizer.audio_seconds() - recognizer.decided_seconds(), options.max_lag_frames * 0.01 + 0.065 + 1e-9)
        << at;
    if (!unwritten.empty()) seen.push_back(unwritten.back());
    written_lag += recognizer.audio_seconds() - written_end;
    decided_lag += recognizer.audio_seconds() - recognizer.decided_seconds();
    ++steps;
  }
  recognizer.finish(phones);
  recognizer.decided_unwritten(unwritten);
  EXPECT_TRUE(unwritten.empty());
  // Every frame said early is the phone written for it later.
  ASSERT_GT(seen.size(), 100u);
  for (const phonetics::PhoneInterval& early : seen)
    for (double t = early.start + 0.005; t < early.end; t += 0.01) {
      const auto written = std::find_if(phones.begin(), phones.end(),
                                        [&](const LivePhone& p) { return p.phone.start <= t && t < p.phone.end; });
      ASSERT_NE(written, phones.end()) << t;
      EXPECT_EQ(written->phone.phone, early.phone) << t;
    }
  // The decided frames run well ahead of the whole phones: a phone's own length is out of the delay.
  EXPECT_LT(decided_lag / steps, 0.7 * written_lag / steps)
      << decided_lag / steps << " s against " << written_lag / steps << " s";
}

TEST(StreamingRecognizer, TheLikelyPhonesAreTheDecidedOnesThenTheBestPathUpToTheHold) {
  StreamingRecognizerOptions options;
  options.max_lag_frames = 10;
  StreamingRecognizer recognizer(shipped_model().model, shipped_model().features, options);
  const std::vector<float>& samples = clip_samples();
  std::vector<LivePhone> phones;
  std::vector<phonetics::PhoneInterval> decided, likely;
  const auto same = [](const phonetics::PhoneInterval& a, const phonetics::PhoneInterval& b) {
    return a.phone == b.phone && a.start == b.start && a.end == b.end;
  };
  int ahead = 0;
  for (std::size_t at = 0; at + 160 <= samples.size(); at += 160) {
    recognizer.push({samples.data() + at, 160}, phones);
    recognizer.decided_unwritten(decided);
    // Holding back the lag or more: the decided phones only.
    recognizer.likely_unwritten(options.max_lag_frames, likely);
    ASSERT_EQ(likely.size(), decided.size()) << at;
    for (std::size_t i = 0; i < likely.size(); ++i) EXPECT_TRUE(same(likely[i], decided[i])) << at;
    EXPECT_NEAR(recognizer.likely_seconds(options.max_lag_frames), recognizer.decided_seconds(), 1e-9);
    for (const int hold : {0, 3}) {
      recognizer.likely_unwritten(hold, likely);
      const double until = recognizer.likely_seconds(hold);
      EXPECT_NEAR(until, std::max(recognizer.decided_seconds(), static_cast<double>(recognizer.frames() - hold) * 0.01),
                  1e-9);
      // The decided part first (the last decided phone perhaps extended), then contiguous to the hold.
      ASSERT_GE(likely.size(), decided.size()) << at;
      for (std::size_t i = 0; i + 1 < decided.size(); ++i) EXPECT_TRUE(same(likely[i], decided[i])) << at;
      for (std::size_t i = 1; i < likely.size(); ++i) {
        EXPECT_EQ(likely[i].start, likely[i - 1].end) << at;
        EXPECT_NE(likely[i].phone, likely[i - 1].phone) << at;
      }
      if (!likely.empty()) {
        EXPECT_NEAR(likely.back().end, until, 1e-9) << at;
      }
      if (hold == 0 && until > recognizer.decided_seconds() + 1e-9) ++ahead;
    }
  }
  EXPECT_GT(ahead, 100) << "the best path runs ahead of the decided one";
}

TEST(StreamingRecognizer, RejectsAbsurdOptions) {
  StreamingRecognizerOptions options;
  options.max_lag_frames = 0;
  EXPECT_THROW(options.validate(), UsageError);
  options.max_lag_frames = 1000000;
  EXPECT_THROW(options.validate(), UsageError);
  options.max_lag_frames = 20;
  EXPECT_NO_THROW(options.validate());
  for (const int frames : {-1, 30001}) {
    StreamingRecognizerOptions gap;
    gap.digital_gap_frames = frames;
    EXPECT_THROW(gap.validate(), UsageError) << frames;
  }
  for (const int frames : {0, -5, 30001}) {
    StreamingRecognizerOptions window;
    window.score_check.window_frames = frames;
    EXPECT_THROW(window.validate(), UsageError) << frames;
  }
  for (const double deviations : {0.0, -1.0, std::nan(""), 1e7}) {
    StreamingRecognizerOptions check;
    check.score_check.max_score_deviations = deviations;
    EXPECT_THROW(check.validate(), UsageError) << deviations;
  }
}

}  // namespace
}  // namespace lipmotion::align
