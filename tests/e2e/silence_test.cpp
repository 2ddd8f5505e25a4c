// Digital silence (runs of exact-zero samples: zero padding, a noise gate, a synthesiser's pauses)
// in recordings that are otherwise good: the embedded clips with zeros added align, recognise and
// animate as without them, their words moved by the zeros; eSpeak NG's raw output trains an
// aligner and aligns. Audio that is nothing but zeros or hiss, and transcripts that do not match,
// are still refused. The clips' sound comes from the ffmpeg CLI (skipped without it).
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <random>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "support/test_support.hpp"

namespace lipmotion {
namespace {

namespace fs = std::filesystem;
using testing::run_cli;
using testing::sample_align;
using testing::sample_dir;
using testing::sample_video;

constexpr int kRate = 16000;

// Each word's start and end, in order.
std::vector<double> word_boundaries(const fs::path& alignment) {
  std::vector<double> times;
  const nlohmann::json json = nlohmann::json::parse(std::ifstream(alignment));
  for (const auto& w : json["words"]) times.insert(times.end(), {w["start"].get<double>(), w["end"].get<double>()});
  return times;
}

class DigitalSilence : public testing::TempDirTest {
 protected:
  // The embedded clip's sound as 16 kHz 16-bit samples, decoded by the ffmpeg CLI.
  std::vector<std::int16_t> clip_sound(const std::string& id) {
    const fs::path raw = temp(id + ".raw");
    const std::string command = "ffmpeg -nostdin -loglevel error -y -i '" + sample_video(id).string() +
                                "' -ac 1 -ar 16000 -f s16le '" + raw.string() + "'";
    if (std::system(command.c_str()) != 0) return {};
    std::ifstream in(raw, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), {});
    std::vector<std::int16_t> samples(bytes.size() / 2);
    std::memcpy(samples.data(), bytes.data(), samples.size() * 2);
    fs::remove(raw);
    return samples;
  }
  // `samples` with `seconds` of zeros inserted before sample `at`, as a WAV file.
  fs::path with_zeros(const std::string& name, std::vector<std::int16_t> samples, std::size_t at, double seconds) {
    samples.insert(samples.begin() + static_cast<std::ptrdiff_t>(at),
                   static_cast<std::size_t>(std::lround(seconds * kRate)), 0);
    const fs::path file = temp(name + ".wav");
    testing::write_wav(file, samples, kRate);
    return file;
  }
  testing::CliResult align(const fs::path& media, const fs::path& transcript, const fs::path& out) {
    return run_cli({"align", media.string(), "--transcript", transcript.string(), "--aligner",
                    testing::shipped_model_file("aligner.hmm").string(), "-o", out.string()});
  }
};

// GRID's recordings start with 0.2-0.5 s of room noise before the first word: zeros before it,
// zeros inside it, and zeros after the last word's silence all leave the words where they were,
// moved by the zeros before them.
TEST_F(DigitalSilence, ZerosBeforeInsideAndAfterTheEdgeSilencesMoveTheWordsByTheirLength) {
  for (const std::string id : {"bbie9s", "lwir2n", "sgac4p"}) {
    const std::vector<std::int16_t> sound = clip_sound(id);
    if (sound.empty()) GTEST_SKIP() << "the ffmpeg CLI is not available";
    const auto original = align(sample_video(id), sample_align(id), temp(id + ".json"));
    ASSERT_EQ(original.exit_code, 0) << original.err;
    const std::vector<double> reference = word_boundaries(temp(id + ".json"));
    ASSERT_EQ(reference.size(), 12u);
    // Halfway into the leading silence, on a frame boundary (10 ms).
    const auto middle = static_cast<std::size_t>(std::floor(reference.front() / 2 / 0.01)) * kRate / 100;
    struct Variant {
      std::string name;
      std::size_t at;
      double seconds;
      double offset;  // of every word
    };
    for (const Variant& v : {Variant{"before", 0, 1.0, 1.0}, Variant{"inside", middle, 0.5, 0.5},
                             Variant{"after", sound.size(), 1.0, 0.0}}) {
      const fs::path media = with_zeros(id + "_" + v.name, sound, v.at, v.seconds);
      const auto r = align(media, sample_align(id), temp(id + "_" + v.name + ".json"));
      ASSERT_EQ(r.exit_code, 0) << id << " " << v.name << ": " << r.err;
      const std::vector<double> moved = word_boundaries(temp(id + "_" + v.name + ".json"));
      ASSERT_EQ(moved.size(), reference.size());
      int close = 0;
      for (std::size_t b = 0; b < moved.size(); ++b)
        if (std::abs(moved[b] - v.offset - reference[b]) <= 0.020 + 1e-9) ++close;
      EXPECT_GE(close, 11) << id << " " << v.name;
    }
  }
}

TEST_F(DigitalSilence, RecognizeAndAnimateTakeAClipWithZerosBeforeIt) {
  const std::vector<std::int16_t> sound = clip_sound("bbie9s");
  if (sound.empty()) GTEST_SKIP() << "the ffmpeg CLI is not available";
  const fs::path media = with_zeros("padded", sound, 0, 1.0);
  const auto recognised = run_cli({"recognize", media.string(), "--aligner",
                                   testing::shipped_model_file("aligner.hmm").string(), "-o", temp("r.json").string()});
  ASSERT_EQ(recognised.exit_code, 0) << recognised.err;
  const nlohmann::json phones = nlohmann::json::parse(std::ifstream(temp("r.json")))["phones"];
  ASSERT_GE(phones.size(), 10u);
  // The zeros are silence: the recognised phones start after them.
  EXPECT_EQ(phones.front()["phone"], "SIL");
  EXPECT_GE(phones.front()["end"].get<double>(), 1.0);
  const auto animated = run_cli({"animate", "--audio", media.string(), "--text", "bin blue in e nine soon", "--model",
                                 testing::shipped_model_file("dpds.json").string(), "-o", temp("padded.mp4").string(),
                                 "--alignment-out", temp("a.json").string(), "--quiet"});
  ASSERT_EQ(animated.exit_code, 0) << animated.err;
  EXPECT_GT(fs::file_size(temp("padded.mp4")), 1000u);
  EXPECT_GE(word_boundaries(temp("a.json")).front(), 1.0);
}

TEST_F(DigitalSilence, NothingButZerosOrHissIsStillRefused) {
  testing::write_wav(temp("zeros.wav"), std::vector<std::int16_t>(3 * kRate, 0));
  std::mt19937 rng(3);
  std::normal_distribution<double> hiss(0.0, 30.0);
  std::vector<std::int16_t> noise(3 * kRate);
  for (auto& s : noise) s = static_cast<std::int16_t>(std::lround(hiss(rng)));
  testing::write_wav(temp("hiss.wav"), noise);
  with_zeros("hiss_after_zeros", noise, 0, 1.0);
  const std::size_t inputs = testing::list_files(temp_dir()).size();
  const std::string model = testing::shipped_model_file("aligner.hmm").string();
  const std::string out = temp("out.json").string();
  EXPECT_TRUE(testing::is_one_error_line(run_cli({"align", temp("zeros.wav").string(), "--text",
                                                  "bin blue in e nine soon", "--aligner", model, "-o", out}),
                                         "digital silence throughout", 1));
  EXPECT_TRUE(
      testing::is_one_error_line(run_cli({"recognize", temp("zeros.wav").string(), "--aligner", model, "-o", out}),
                                 "digital silence throughout", 1));
  for (const char* hissing : {"hiss.wav", "hiss_after_zeros.wav"})
    EXPECT_TRUE(testing::is_one_error_line(
        run_cli({"align", temp(hissing).string(), "--text", "bin blue in e nine soon", "--aligner", model, "-o", out}),
        "no speech", 1))
        << hissing;
  EXPECT_EQ(testing::list_files(temp_dir()).size(), inputs) << "a refused run left a file";
}

// Every embedded clip, with a second of zeros before it, aligns to its own sentence; aligned to
// the next clip's sentence it is refused, with the zeros and without (one `align` per corpus).
TEST_F(DigitalSilence, WrongSentencesAreStillRefusedWithZerosAndWithout) {
  const std::vector<std::string> ids = testing::sample_ids();
  ASSERT_EQ(ids.size(), 30u);
  fs::create_directories(temp("padded"));
  fs::create_directories(temp("wrong"));
  for (std::size_t i = 0; i < ids.size(); ++i) {
    const std::vector<std::int16_t> sound = clip_sound(ids[i]);
    if (sound.empty()) GTEST_SKIP() << "the ffmpeg CLI is not available";
    fs::rename(with_zeros(ids[i], sound, 0, 1.0), temp("padded") / (ids[i] + ".wav"));
    fs::copy_file(sample_align(ids[(i + 1) % ids.size()]), temp("wrong") / (ids[i] + ".align"));
  }
  const auto align_corpus = [&](const fs::path& media, const fs::path& transcripts, const fs::path& out) {
    return run_cli({"align", media.string(), "--transcripts", transcripts.string(), "--aligner",
                    testing::shipped_model_file("aligner.hmm").string(), "-o", out.string()});
  };
  const auto right = align_corpus(temp("padded"), sample_dir() / "align", temp("right"));
  EXPECT_EQ(right.exit_code, 0) << right.err;
  EXPECT_EQ(testing::list_files(temp("right")).size(), 30u);
  for (const fs::path& media : {sample_dir() / "video", temp("padded")}) {
    const auto wrong = align_corpus(media, temp("wrong"), temp("wrong_out"));
    EXPECT_EQ(wrong.exit_code, 1) << media;
    std::size_t refused = 0;
    for (std::size_t at = wrong.err.find("does not match the audio"); at != std::string::npos;
         at = wrong.err.find("does not match the audio", at + 1))
      ++refused;
    EXPECT_EQ(refused, 30u) << media << ": " << wrong.err;
    EXPECT_TRUE(!fs::exists(temp("wrong_out")) || testing::list_files(temp("wrong_out")).empty());
  }
}

TEST_F(DigitalSilence, EmptyAndTooLongTranscriptsAreStillRefused) {
  const std::vector<std::int16_t> sound = clip_sound("bbie9s");
  if (sound.empty()) GTEST_SKIP() << "the ffmpeg CLI is not available";
  const fs::path padded = with_zeros("padded", sound, 0, 1.0);
  // Ten seconds of zeros after the words: long enough for ten sentences, but nothing is said there.
  const fs::path trailing = with_zeros("trailing", sound, sound.size(), 10.0);
  testing::write_file(temp("empty.txt"), " \n");
  std::string ten, forty;
  for (int i = 0; i < 10; ++i) ten += "bin blue in e nine soon ";
  for (int i = 0; i < 40; ++i) forty += "place green with q seven again ";
  testing::write_file(temp("ten.txt"), ten + "\n");
  testing::write_file(temp("forty.txt"), forty + "\n");
  EXPECT_TRUE(testing::is_one_error_line(align(padded, temp("empty.txt"), temp("out.json")), "no words", 1));
  EXPECT_TRUE(testing::is_one_error_line(align(padded, temp("forty.txt"), temp("out.json")), "too long", 1));
  EXPECT_TRUE(
      testing::is_one_error_line(align(trailing, temp("ten.txt"), temp("out.json")), "the rest is digital silence", 1));
  EXPECT_FALSE(fs::exists(temp("out.json")));
}

// eSpeak NG's output as it comes (digital silence at the edges and in stop closures) trains an
// aligner of its voice, which aligns another sentence of the same voice near eSpeak's own times.
TEST_F(DigitalSilence, ESpeakRawOutputTrainsAnAlignerAndAligns) {
  const std::vector<std::string> sentences = {
      "bin blue at f two now",       "lay green by a five soon",    "place red in c eight please",
      "set white with t one again",  "bin green with u nine now",   "lay red at b three soon",
      "place white by d six please", "set blue in o four again",    "bin red by e seven soon",
      "lay white in g zero now",     "place blue with h two again", "set green at i one please",
      "bin white in j five again",   "lay blue with k six now",     "place green at l nine soon",
      "set red by m eight now"};
  fs::create_directories(temp("media"));
  fs::create_directories(temp("txt"));
  for (std::size_t i = 0; i < sentences.size(); ++i) {
    std::string id = "s";  // (not "s" + ...: GCC 12 warns falsely, -Wrestrict)
    id += std::to_string(i);
    testing::write_file(temp("txt") / (id + ".txt"), sentences[i] + "\n");
    const auto said = run_cli({"--quiet", "say", sentences[i], "-o", (temp("media") / (id + ".wav")).string()});
    ASSERT_EQ(said.exit_code, 0) << said.err;
  }
  const auto trained = run_cli({"aligner", "train", temp("media").string(), "--transcripts", temp("txt").string(),
                                "--mixtures", "2", "-o", temp("voice.hmm").string()});
  ASSERT_EQ(trained.exit_code, 0) << trained.err;
  const std::string text = "place red at n four again";
  const auto said =
      run_cli({"--quiet", "say", text, "-o", temp("new.wav").string(), "--alignment", temp("espeak.json").string()});
  ASSERT_EQ(said.exit_code, 0) << said.err;
  const auto aligned = run_cli({"align", temp("new.wav").string(), "--text", text, "--aligner",
                                temp("voice.hmm").string(), "-o", temp("new.json").string()});
  ASSERT_EQ(aligned.exit_code, 0) << aligned.err;
  // eSpeak's word events are not acoustic boundaries (they sit some 10-50 ms off): every word's
  // middle still falls inside eSpeak's interval for it.
  const std::vector<double> ours = word_boundaries(temp("new.json"));
  const std::vector<double> espeak = word_boundaries(temp("espeak.json"));
  ASSERT_EQ(ours.size(), 12u);
  ASSERT_EQ(espeak.size(), 12u);
  for (std::size_t w = 0; w < 6; ++w) {
    const double middle = (ours[2 * w] + ours[2 * w + 1]) / 2;
    EXPECT_GT(middle, espeak[2 * w]) << "word " << w;
    EXPECT_LT(middle, espeak[2 * w + 1]) << "word " << w;
  }
}

}  // namespace
}  // namespace lipmotion
