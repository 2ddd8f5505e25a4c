// `lipmotion animate --audio`: a recorded GRID clip to phones (forced alignment with its words,
// phone recognition without, or a given alignment), to face parameters by the shipped DPDS, to
// video with the clip's sound; and how it fails. The checks compare with `lipmotion align` and
// `recognize` on the same clip, and with the clip's real face track.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <random>
#include <sstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "support/test_support.hpp"

namespace lipmotion {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using testing::run_cli;
using testing::sample_dir;
using testing::sample_video;

constexpr const char* kClip = "bbie9s";  // "bin blue in e nine soon"

std::string dpds() { return (testing::shipped_model_file("dpds.json")).string(); }

// The data rows of a track file: each row's phone and features.
struct TrackRows {
  std::vector<std::string> phones;
  std::vector<std::vector<double>> features;
};

TrackRows read_rows(const fs::path& file) {
  TrackRows rows;
  std::ifstream in(file);
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line.front() < '0' || line.front() > '9') continue;
    std::istringstream fields(line);
    std::string frame, t, phone, value;
    std::getline(fields, frame, ','), std::getline(fields, t, ','), std::getline(fields, phone, ',');
    rows.phones.push_back(phone);
    rows.features.emplace_back();
    while (std::getline(fields, value, ',')) rows.features.back().push_back(std::stod(value));
  }
  return rows;
}

// Root mean square distance between two tracks' motions over the frames both have: each
// feature less its mean over those frames, since a recording's mean face (its lighting, the head's
// distance) is not something phones can predict.
double motion_distance(const TrackRows& a, const TrackRows& b) {
  const std::size_t frames = std::min(a.features.size(), b.features.size());
  const std::size_t dim = a.features.front().size();
  std::vector<double> difference_mean(dim, 0.0);
  for (std::size_t f = 0; f < frames; ++f)
    for (std::size_t k = 0; k < dim; ++k)
      difference_mean[k] += (a.features[f][k] - b.features[f][k]) / static_cast<double>(frames);
  double sum = 0.0;
  for (std::size_t f = 0; f < frames; ++f)
    for (std::size_t k = 0; k < dim; ++k) sum += std::pow(a.features[f][k] - b.features[f][k] - difference_mean[k], 2);
  return std::sqrt(sum / static_cast<double>(frames * dim));
}

nlohmann::json read_json(const fs::path& file) { return nlohmann::json::parse(std::ifstream(file)); }

// Each phone interval as "PHONE start end", for comparing alignments exactly.
std::vector<std::string> phone_intervals(const nlohmann::json& alignment) {
  std::vector<std::string> out;
  for (const auto& p : alignment["phones"])
    out.push_back(p["phone"].get<std::string>() + " " + std::to_string(p["start"].get<double>()) + " " +
                  std::to_string(p["end"].get<double>()));
  return out;
}

std::size_t mfcc_frames(const fs::path& media, const fs::path& csv) {
  const auto r = run_cli({"mfcc", media.string(), "-o", csv.string()});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return read_rows(csv).features.size();
}

class AnimateAudioTest : public testing::TempDirTest {
 protected:
  // One error line naming `part`, a non-zero exit, nothing left behind.
  void expect_failure(const std::vector<std::string>& args, const std::string& part) {
    const auto before = testing::list_files(temp_dir());
    const auto r = run_cli(args);
    EXPECT_NE(r.exit_code, 0) << r.err;
    EXPECT_EQ(r.err.rfind("lipmotion: error: ", 0), 0u) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_THAT(r.err, HasSubstr(part));
    EXPECT_EQ(testing::list_files(temp_dir()), before) << "left files behind: " << r.err;
  }
};

TEST_F(AnimateAudioTest, AlignedClipGivesVideoTrackAndTheAlignmentOfAlign) {
  const fs::path clip = sample_video(kClip);
  const auto r = run_cli({"animate", "--audio", clip.string(), "--text", "bin blue in e nine soon", "--model", dpds(),
                          "-o", temp("clip.mp4").string(), "--track-out", temp("clip.track.csv").string(),
                          "--alignment-out", temp("clip.json").string(), "--quiet"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto aligned =
      run_cli({"align", clip.string(), "--text", "bin blue in e nine soon", "-o", temp("align.json").string()});
  ASSERT_EQ(aligned.exit_code, 0) << aligned.err;
  const nlohmann::json mine = read_json(temp("clip.json")), reference = read_json(temp("align.json"));
  EXPECT_EQ(phone_intervals(mine), phone_intervals(reference));
  EXPECT_EQ(mine["words"].size(), 6u);
  EXPECT_EQ(mine["audio"], kClip + std::string(".mpg"));

  // One frame for each 40 ms that starts within the audio, each with the phone voted from the alignment.
  const double duration = mine["duration"].get<double>();
  const TrackRows track = read_rows(temp("clip.track.csv"));
  EXPECT_EQ(track.features.size(), static_cast<std::size_t>(std::ceil(duration * 25.0 - 1e-9)));
  const auto voted =
      run_cli({"labels", temp("align.json").string(), "--fps", "25", "-o", temp("voted.track.csv").string()});
  ASSERT_EQ(voted.exit_code, 0) << voted.err;
  EXPECT_EQ(track.phones, read_rows(temp("voted.track.csv")).phones);
  ASSERT_EQ(track.features.front().size(), 32u);

  // The video's sound is the clip's: as many 10 ms MFCC frames (AAC priming and padding aside).
  const double clip_frames = static_cast<double>(mfcc_frames(clip, temp("clip.csv")));
  EXPECT_NEAR(static_cast<double>(mfcc_frames(temp("clip.mp4"), temp("mp4.csv"))), clip_frames, 6.0);
  EXPECT_NEAR(clip_frames / 100.0, duration, 0.02);

  // The aligner's boundary options reach it as `align`'s do.
  const std::vector<std::string> plain = {"--no-posterior-boundaries", "--no-boundary-corrections"};
  std::vector<std::string> animate = {"animate",
                                      "--audio",
                                      clip.string(),
                                      "--text",
                                      "bin blue in e nine soon",
                                      "--model",
                                      dpds(),
                                      "--alignment-out",
                                      temp("plain_animate.json").string(),
                                      "--quiet"};
  std::vector<std::string> align = {
      "align", clip.string(), "--text", "bin blue in e nine soon", "-o", temp("plain_align.json").string()};
  animate.insert(animate.end(), plain.begin(), plain.end());
  align.insert(align.end(), plain.begin(), plain.end());
  const auto plain_animate = run_cli(animate), plain_align = run_cli(align);
  ASSERT_EQ(plain_animate.exit_code, 0) << plain_animate.err;
  ASSERT_EQ(plain_align.exit_code, 0) << plain_align.err;
  EXPECT_EQ(phone_intervals(read_json(temp("plain_animate.json"))),
            phone_intervals(read_json(temp("plain_align.json"))));
  EXPECT_NE(phone_intervals(read_json(temp("plain_animate.json"))), phone_intervals(mine));
}

TEST_F(AnimateAudioTest, TheAudioDrivesTheFace) {
  // The clip's own audio gives a face that moves more like the clip's real (tracked) face than
  // the same model driven by other clips' phones: the speech, not the model's average, moves the
  // mouth. bbir7s ("bin blue in r seven soon") shares four of the clip's six words and nearly
  // their timing, so its phones drive the face about as near: within 1% is asked of it.
  const fs::path clip = sample_video(kClip);
  const auto r = run_cli({"animate", "--audio", clip.string(), "--transcript", testing::sample_align(kClip).string(),
                          "--model", dpds(), "--track-out", temp("clip.track.csv").string(), "--quiet"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const TrackRows real = read_rows(sample_dir() / "tracks" / (kClip + std::string(".track.csv")));
  const double own = motion_distance(read_rows(temp("clip.track.csv")), real);
  // Among them the nearest sentences: "bin blue in r seven soon", "place blue in i zero now".
  for (const std::string other : {"bgig7s", "bbir7s", "pbiizn", "lwir2n", "pgix8p", "sbwb4p", "swao5s"}) {
    const fs::path out = temp(other + ".track.csv");
    const auto generated =
        run_cli({"generate", "--model", dpds(), "--alignment",
                 (sample_dir() / "alignments" / (other + ".json")).string(), "--fps", "25", "-o", out.string()});
    ASSERT_EQ(generated.exit_code, 0) << generated.err;
    const double allowance = other == "bbir7s" ? 1.01 : 1.0;
    EXPECT_LT(own, allowance * motion_distance(read_rows(out), real)) << "driven by " << other << "'s phones";
  }
}

TEST_F(AnimateAudioTest, WithoutWordsThePhonesAreRecognised) {
  const fs::path clip = sample_video("lwir2n");
  const auto r = run_cli({"animate", "--audio", clip.string(), "--model", dpds(), "--fps", "30000/1001", "--track-out",
                          temp("r.track.csv").string(), "--alignment-out", temp("r.json").string(), "--quiet"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto recognized = run_cli({"recognize", clip.string(), "-o", temp("recognize.json").string()});
  ASSERT_EQ(recognized.exit_code, 0) << recognized.err;
  const nlohmann::json mine = read_json(temp("r.json"));
  EXPECT_TRUE(mine["words"].empty());
  EXPECT_EQ(phone_intervals(mine), phone_intervals(read_json(temp("recognize.json"))));
  const auto voted =
      run_cli({"labels", temp("r.json").string(), "--fps", "30000/1001", "-o", temp("voted.track.csv").string()});
  ASSERT_EQ(voted.exit_code, 0) << voted.err;
  EXPECT_EQ(read_rows(temp("r.track.csv")).phones, read_rows(temp("voted.track.csv")).phones);
}

TEST_F(AnimateAudioTest, AGivenAlignmentSkipsTheAligner) {
  // The clip's phones from a file: the same frames as `generate` makes from that file and the
  // clip's sound (the shipped model's audio conditioning).
  const fs::path alignment = sample_dir() / "alignments" / (kClip + std::string(".json"));
  const auto r = run_cli({"animate", "--audio", sample_video(kClip).string(), "--alignment", alignment.string(),
                          "--model", dpds(), "--track-out", temp("given.track.csv").string(), "--alignment-out",
                          temp("given.TextGrid").string(), "--quiet"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto generated = run_cli({"generate", "--model", dpds(), "--alignment", alignment.string(), "--fps", "25",
                                  "--audio", sample_video(kClip).string(), "-o", temp("generated.track.csv").string()});
  ASSERT_EQ(generated.exit_code, 0) << generated.err;
  const TrackRows given = read_rows(temp("given.track.csv")), expected = read_rows(temp("generated.track.csv"));
  EXPECT_EQ(given.phones, expected.phones);
  EXPECT_EQ(given.features, expected.features);
  EXPECT_TRUE(fs::exists(temp("given.TextGrid")));
}

// A 16-bit mono PCM WAV at 16 kHz.
void write_wav(const fs::path& path, const std::vector<std::int16_t>& samples) {
  const auto bytes = static_cast<std::uint32_t>(2 * samples.size());
  std::string header(44, '\0');
  header.replace(0, 4, "RIFF").replace(8, 8, "WAVEfmt ").replace(36, 4, "data");
  const auto put = [&](std::size_t at, std::uint32_t value, int size) {
    for (int i = 0; i < size; ++i)
      header[at + static_cast<std::size_t>(i)] = static_cast<char>((value >> (8 * i)) & 0xff);
  };
  put(4, 36 + bytes, 4), put(16, 16, 4), put(20, 1, 2), put(22, 1, 2), put(24, 16000, 4), put(28, 32000, 4),
      put(32, 2, 2), put(34, 16, 2), put(40, bytes, 4);
  std::ofstream out(path, std::ios::binary);
  out << header;
  out.write(reinterpret_cast<const char*>(samples.data()), bytes);
}

TEST_F(AnimateAudioTest, BadAudioAndConflictingOptionsFailWithOneLineAndLeaveNothing) {
  const std::string clip = sample_video(kClip).string();
  const std::string mp4 = temp("out.mp4").string(), track = temp("out.track.csv").string();
  write_wav(temp("silence.wav"), std::vector<std::int16_t>(32000, 0));
  std::mt19937 rng(7);
  std::normal_distribution<double> loud_hiss(0.0, 3000.0);
  std::vector<std::int16_t> noise(32000);
  for (auto& sample : noise) sample = static_cast<std::int16_t>(std::clamp(loud_hiss(rng), -32768.0, 32767.0));
  write_wav(temp("noise.wav"), noise);
  std::ofstream(temp("garbage.wav"), std::ios::binary) << std::string(4000, '\x5a');
  std::ofstream(temp("long.lab")) << "0 30000000 SIL\n30000000 50000000 B\n";
  std::ofstream(temp("gap.lab")) << "0 10000000 SIL\n11000000 29780000 B\n";
  const std::string model = dpds();
  expect_failure({"animate", "--audio", temp("missing.wav").string(), "--model", model, "-o", mp4}, "missing.wav");
  expect_failure({"animate", "--audio", temp("garbage.wav").string(), "--model", model, "-o", mp4}, "garbage.wav");
  expect_failure({"animate", "--audio", temp("silence.wav").string(), "--text", "bin blue in e nine soon", "--model",
                  model, "-o", mp4, "--track-out", track},
                 "no speech");
  // Digital silence: phone recognition scores it far below any speech of the speaker (`recognize` refuses it too).
  expect_failure({"animate", "--audio", temp("silence.wav").string(), "--model", model, "-o", mp4}, "digital silence");
  expect_failure({"recognize", temp("silence.wav").string(), "-o", temp("out.json").string()}, "digital silence");
  // Noise: recognised as silence throughout, nothing to animate.
  expect_failure({"animate", "--audio", temp("noise.wav").string(), "--model", model, "-o", mp4}, "no speech");
  // Another sentence of the same grammar: the aligner's mismatch check refuses it.
  expect_failure({"animate", "--audio", clip, "--text", "place green with q seven again", "--model", model, "-o", mp4,
                  "--track-out", track},
                 "does not match the audio");
  expect_failure(
      {"animate", "--audio", clip, "--text", "bin blue qzxvw", "--strict-lexicon", "--model", model, "-o", mp4},
      "unknown words: qzxvw");
  // GRID's .align has no phones inside the words, a .lab may leave gaps; an alignment of
  // something longer is not this audio's.
  expect_failure(
      {"animate", "--audio", clip, "--alignment", testing::sample_align(kClip).string(), "--model", model, "-o", mp4},
      "give it as --transcript");
  expect_failure({"animate", "--audio", clip, "--alignment", temp("gap.lab").string(), "--model", model, "-o", mp4},
                 "frame 25 (t = 1.000 s) has no phone");
  expect_failure({"animate", "--audio", clip, "--alignment", temp("long.lab").string(), "--model", model, "-o", mp4},
                 "not this audio's alignment");
  // Options that belong to eSpeak NG, or to audio input, in the wrong place.
  expect_failure({"animate", "--audio", clip, "--text-file", temp("long.lab").string(), "--model", model, "-o", mp4},
                 "--text-file");
  expect_failure({"animate", "--audio", clip, "--voice", "en-gb", "--model", model, "-o", mp4}, "--voice");
  expect_failure({"animate", "--audio", clip, "--audio-out", temp("out.wav").string(), "--model", model, "-o", mp4},
                 "--audio-out");
  expect_failure({"animate", "--audio", clip, "--text", "bin", "--transcript", testing::sample_align(kClip).string(),
                  "--model", model, "-o", mp4},
                 "--transcript");
  expect_failure({"animate", "--audio", clip, "--text", "bin", "--alignment", temp("long.lab").string(), "--model",
                  model, "-o", mp4},
                 "--alignment");
  expect_failure({"animate", "--text", "bin", "--transcript", temp("long.lab").string(), "--model", model, "-o", mp4},
                 "--transcript");
  expect_failure({"animate", "--text", "bin", "--aligner", temp("long.lab").string(), "--model", model, "-o", mp4},
                 "--audio");
  expect_failure({"animate", "--text", "bin", "--no-boundary-corrections", "--model", model, "-o", mp4},
                 "go with --audio");
  for (const char* fps : {"0", "-25", "5000", "abc"})
    expect_failure({"animate", "--audio", clip, "--model", model, "-o", mp4, "--fps", fps}, fps);
  expect_failure({"animate", "--audio", clip, "--model", model, "-o", clip}, "overwrite an input");
  expect_failure({"animate", "--audio", clip, "--model", model, "--aligner", temp("missing.hmm").string(), "-o", mp4},
                 "missing.hmm");
}

}  // namespace
}  // namespace lipmotion
