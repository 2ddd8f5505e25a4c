// `lipmotion listen` end to end on the embedded clips with the shipped aligner: phones near
// offline recognition's accuracy, the same output from raw PCM on stdin as from the file, a
// track when piped into `lipmotion stream`, and every bad input one clear line (or, for empty
// input, an empty output), never a hang.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/edit_distance.hpp"
#include "support/test_support.hpp"

namespace lipmotion {
namespace {

namespace fs = std::filesystem;
using testing::run_cli;

fs::path shipped_model() { return testing::shipped_model_file("aligner.hmm"); }

struct Line {
  double start = 0, end = 0;
  std::string phone;
};

std::vector<Line> parse_lines(const std::string& out) {
  std::vector<Line> lines;
  std::istringstream in(out);
  std::string text;
  while (std::getline(in, text)) {
    std::istringstream fields(text);
    Line line;
    std::string extra;
    if (!(fields >> line.start >> line.end >> line.phone) || (fields >> extra)) {
      ADD_FAILURE() << "not a START END PHONE line: '" << text << "'";
      continue;
    }
    lines.push_back(line);
  }
  return lines;
}

// Phones other than silence, from listen's lines or an alignment JSON.
std::vector<std::string> speech(const std::vector<Line>& lines) {
  std::vector<std::string> out;
  for (const Line& l : lines)
    if (l.phone != "SIL") out.push_back(l.phone);
  return out;
}
std::vector<std::string> speech(const fs::path& json_file) {
  std::vector<std::string> out;
  const nlohmann::json alignment = nlohmann::json::parse(std::ifstream(json_file));
  for (const auto& p : alignment["phones"])
    if (p["phone"] != "SIL") out.push_back(p["phone"]);
  return out;
}

std::size_t edit_distance(const std::vector<std::string>& a, const std::vector<std::string>& b) {
  return lipmotion::edit_distance(std::span<const std::string>(a), std::span<const std::string>(b));
}

void write_wav(const fs::path& path, const std::string& pcm, int rate) {
  std::ofstream out(path, std::ios::binary);
  const auto u32 = [&](std::uint32_t v) { out.write(reinterpret_cast<const char*>(&v), 4); };
  const auto u16 = [&](std::uint16_t v) { out.write(reinterpret_cast<const char*>(&v), 2); };
  const auto bytes = static_cast<std::uint32_t>(pcm.size());
  out.write("RIFF", 4), u32(36 + bytes), out.write("WAVEfmt ", 8), u32(16), u16(1), u16(1),
      u32(static_cast<std::uint32_t>(rate)), u32(static_cast<std::uint32_t>(rate) * 2), u16(2), u16(16),
      out.write("data", 4), u32(bytes);
  out.write(pcm.data(), static_cast<std::streamsize>(pcm.size()));
}

// The samples of a 16-bit mono WAV (the data chunk's bytes).
std::string wav_data(const fs::path& path) {
  const std::string wav = testing::file_contents(path);
  const auto data = wav.find("data");
  if (data == std::string::npos || data + 8 > wav.size()) return {};
  std::uint32_t size = 0;
  std::copy_n(wav.data() + data + 4, 4, reinterpret_cast<char*>(&size));
  return wav.substr(data + 8, std::min<std::size_t>(size, wav.size() - data - 8));
}

class ListenCli : public testing::TempDirTest {};

TEST_F(ListenCli, PhonesOfEmbeddedClipsAreNearlyAsGoodAsOfflineRecognition) {
  std::size_t reference_phones = 0, offline_errors = 0, live_errors = 0;
  for (const std::string id : {"bbie9s", "bbir7s", "bbwg2p", "bgig7s", "lbbk6p", "pbiizn", "sgac4p", "swao5s"}) {
    const fs::path clip = testing::sample_video(id);
    const fs::path forced = temp(id + ".forced.json"), recognized = temp(id + ".recognized.json");
    ASSERT_EQ(
        run_cli({"align", clip.string(), "--transcript", testing::sample_align(id).string(), "-o", forced.string()})
            .exit_code,
        0);
    ASSERT_EQ(run_cli({"recognize", clip.string(), "-o", recognized.string()}).exit_code, 0);
    const auto live = run_cli({"listen", "--input", clip.string(), "--aligner", shipped_model().string()});
    ASSERT_EQ(live.exit_code, 0) << live.err;
    const std::vector<Line> lines = parse_lines(live.out);
    ASSERT_FALSE(lines.empty());
    // The phones tile the audio from 0 to its end (a GRID clip lasts about 3 s).
    EXPECT_EQ(lines.front().start, 0.0);
    for (std::size_t i = 1; i < lines.size(); ++i) {
      EXPECT_DOUBLE_EQ(lines[i].start, lines[i - 1].end) << id;
      // Neighbouring silences are merged, except that a long one is written in pieces of at
      // least the lag (20 frames) as it is decided.
      if (lines[i].phone == "SIL" && lines[i - 1].phone == "SIL") {
        EXPECT_GE(lines[i - 1].end - lines[i - 1].start, 0.2 - 1e-9) << id << " line " << i;
      }
    }
    EXPECT_NEAR(lines.back().end, 3.0, 0.1) << id;
    const auto truth = speech(forced);
    reference_phones += truth.size();
    offline_errors += edit_distance(truth, speech(recognized));
    live_errors += edit_distance(truth, speech(lines));
  }
  ASSERT_GT(reference_phones, 100u);
  const double offline = static_cast<double>(offline_errors) / static_cast<double>(reference_phones);
  const double live = static_cast<double>(live_errors) / static_cast<double>(reference_phones);
  EXPECT_LT(offline, 0.25);
  EXPECT_LT(live, offline + 0.05) << "offline PER " << offline << ", live " << live;
}

TEST_F(ListenCli, RawPcmOnStdinGivesWhatTheFileGives) {
  const fs::path spoken = temp("spoken.wav");
  ASSERT_EQ(run_cli({"say", "Place green with q seven again.", "-o", spoken.string()}).exit_code, 0);
  const std::string pcm = wav_data(spoken);  // eSpeak's 22050 Hz samples
  ASSERT_GT(pcm.size(), 22050u);
  // At the model's rate (the samples taken as 16 kHz audio: no resampling), and at eSpeak's own
  // rate (resampled on the way in, the same way for the file and for stdin).
  const fs::path as_16k = temp("as16k.wav");
  write_wav(as_16k, pcm, 16000);
  const auto from_file = run_cli({"listen", "--input", as_16k.string()});
  const auto from_stdin = run_cli({"listen"}, pcm);
  ASSERT_EQ(from_file.exit_code, 0) << from_file.err;
  ASSERT_EQ(from_stdin.exit_code, 0) << from_stdin.err;
  EXPECT_FALSE(parse_lines(from_file.out).empty());
  EXPECT_EQ(from_stdin.out, from_file.out);

  const auto resampled_file = run_cli({"listen", "--input", spoken.string()});
  const auto resampled_stdin = run_cli({"listen", "--rate", "22050"}, pcm);
  ASSERT_EQ(resampled_file.exit_code, 0) << resampled_file.err;
  ASSERT_EQ(resampled_stdin.exit_code, 0) << resampled_stdin.err;
  EXPECT_EQ(resampled_stdin.out, resampled_file.out);
  const auto lines = parse_lines(resampled_stdin.out);
  ASSERT_FALSE(lines.empty());
  EXPECT_NEAR(lines.back().end, static_cast<double>(pcm.size() / 2) / 22050.0, 0.002);
}

TEST_F(ListenCli, PipedIntoStreamMakesATrack) {
  const auto listened = run_cli({"listen", "--input", testing::sample_video("bbie9s").string(), "--lag", "10"});
  ASSERT_EQ(listened.exit_code, 0) << listened.err;
  const fs::path dpds = testing::shipped_model_file("dpds.json");
  const auto streamed = run_cli({"stream", "--model", dpds.string(), "--fps", "25"}, listened.out);
  ASSERT_EQ(streamed.exit_code, 0) << streamed.err;
  std::istringstream track(streamed.out);
  std::string line;
  ASSERT_TRUE(std::getline(track, line));
  EXPECT_EQ(line, "# fps=25");
  std::size_t rows = 0;
  while (std::getline(track, line))
    if (!line.empty() && line[0] != '#' && std::isdigit(static_cast<unsigned char>(line[0]))) ++rows;
  // bbie9s lasts 2.978 s: frames [k/25, (k+1)/25) for k = 0 … 74.
  EXPECT_GE(rows, 74u);
  EXPECT_LE(rows, 75u);
}

TEST_F(ListenCli, ZerosOnStdinAreSilenceAndChangeNoPhone) {
  // The clip as 16 kHz PCM from the ffmpeg CLI; then with 1 s of zeros before and after it (a
  // muted microphone), which wrecked the features before listen took digital silence apart.
  const fs::path raw = temp("clip.raw");
  const std::string command = "ffmpeg -nostdin -loglevel error -y -i '" + testing::sample_video("bbie9s").string() +
                              "' -ac 1 -ar 16000 -f s16le '" + raw.string() + "'";
  if (std::system(command.c_str()) != 0) GTEST_SKIP() << "the ffmpeg CLI is not available";
  const std::string pcm = testing::file_contents(raw);
  const auto plain = run_cli({"listen"}, pcm);
  ASSERT_EQ(plain.exit_code, 0) << plain.err;
  const std::string zeros(32000, '\0');
  const auto padded = run_cli({"listen"}, zeros + pcm + zeros);
  ASSERT_EQ(padded.exit_code, 0) << padded.err;
  EXPECT_EQ(padded.err, "");
  const std::vector<Line> lines = parse_lines(padded.out);
  ASSERT_GT(speech(lines).size(), 10u);
  EXPECT_EQ(speech(lines), speech(parse_lines(plain.out)));
  for (const Line& l : lines)
    if (l.start < 1.0 || l.end > 1.0 + static_cast<double>(pcm.size() / 2) / 16000 + 0.03) {
      EXPECT_EQ(l.phone, "SIL") << l.start;
    }
  EXPECT_NEAR(lines.back().end, static_cast<double>(pcm.size() / 2) / 16000 + 2.0, 1e-6);
  // Nothing but zeros is silence.
  const auto muted = run_cli({"listen"}, zeros);
  ASSERT_EQ(muted.exit_code, 0) << muted.err;
  EXPECT_TRUE(speech(parse_lines(muted.out)).empty());
  EXPECT_FALSE(parse_lines(muted.out).empty());
}

TEST_F(ListenCli, AnotherVoiceIsSilenceWithOneWarning) {
  // eSpeak NG is not the GRID s1 speaker: offline recognize refuses it, listen writes SIL once
  // its score check has judged (25 frames with sound and the lag) and warns once.
  const fs::path spoken = temp("spoken.wav");
  ASSERT_EQ(run_cli({"say", "Place green with q seven again, bin blue at f two now.", "-o", spoken.string()}).exit_code,
            0);
  const fs::path report = temp("report.json");
  const auto checked = run_cli({"listen", "--input", spoken.string(), "--report", report.string()});
  ASSERT_EQ(checked.exit_code, 0) << checked.err;
  EXPECT_EQ(std::count(checked.err.begin(), checked.err.end(), '\n'), 1) << checked.err;
  EXPECT_NE(checked.err.find("warning"), std::string::npos) << checked.err;
  EXPECT_NE(checked.err.find("Writing SIL"), std::string::npos) << checked.err;
  const std::vector<Line> lines = parse_lines(checked.out);
  ASSERT_FALSE(lines.empty());
  for (const Line& l : lines)
    if (l.start >= 0.5) {
      EXPECT_EQ(l.phone, "SIL") << l.start;
    }
  const nlohmann::json summary = nlohmann::json::parse(std::ifstream(report));
  EXPECT_GT(summary["score_check"]["refused_phones"].get<int>(), 0);
  EXPECT_LT(summary["score_check"]["lowest_margin"].get<double>(), 0.0);
  // Without the check, eSpeak's voice comes out as phones.
  const auto unchecked = run_cli({"listen", "--input", spoken.string(), "--no-score-check"});
  ASSERT_EQ(unchecked.exit_code, 0) << unchecked.err;
  EXPECT_EQ(unchecked.err, "");
  const std::vector<Line> phones = parse_lines(unchecked.out);
  EXPECT_GT(
      std::count_if(phones.begin(), phones.end(), [](const Line& l) { return l.start >= 1.2 && l.phone != "SIL"; }), 5);
  // The speaker's own clip passes without a word on stderr.
  const auto own = run_cli({"listen", "--input", testing::sample_video("bbie9s").string()});
  ASSERT_EQ(own.exit_code, 0) << own.err;
  EXPECT_EQ(own.err, "");
}

TEST_F(ListenCli, BadInputIsOneClearLineOrAnEmptyOutput) {
  const auto empty = run_cli({"listen"});
  EXPECT_EQ(empty.exit_code, 0) << empty.err;
  EXPECT_EQ(empty.out, "");
  const auto short_input = run_cli({"listen"}, std::string(300, '\0'));  // 150 samples: less than one window
  EXPECT_EQ(short_input.exit_code, 0) << short_input.err;
  EXPECT_EQ(short_input.out, "");

  EXPECT_TRUE(testing::is_one_error_line(run_cli({"listen"}, std::string(3201, '\x01')), "odd number of bytes", 1));
  for (const std::string rate : {"0", "-16000", "10", "1000000000", "abc"})
    EXPECT_TRUE(testing::is_one_error_line(run_cli({"listen", "--rate", rate}, std::string(3200, '\0')), "rate", 2))
        << rate;
  for (const std::string lag : {"0", "-3", "100000000", "x"})
    EXPECT_TRUE(testing::is_one_error_line(run_cli({"listen", "--lag", lag}, std::string(3200, '\0')), "lag", 2))
        << lag;
  EXPECT_TRUE(testing::is_one_error_line(
      run_cli({"listen", "--rate", "16000", "--input", testing::sample_video("bbie9s").string()}), "--rate", 2));
  for (const std::string frames : {"0", "-1", "30001", "x"})
    EXPECT_TRUE(
        testing::is_one_error_line(run_cli({"listen", "--score-window", frames}, std::string(3200, '\0')), "window", 2))
        << frames;
  for (const std::string deviations : {"0", "-2", "nan", "x"})
    EXPECT_TRUE(testing::is_one_error_line(
        run_cli({"listen", "--max-score-deviations", deviations}, std::string(3200, '\0')), "deviations", 2))
        << deviations;
  for (const std::string frames : {"-1", "30001", "x"})
    EXPECT_TRUE(
        testing::is_one_error_line(run_cli({"listen", "--digital-gap", frames}, std::string(3200, '\0')), "gap", 2))
        << frames;

  EXPECT_TRUE(testing::is_one_error_line(
      run_cli({"listen", "--aligner", temp("missing.hmm").string()}, std::string(3200, '\0')), "missing.hmm", 1));
  const fs::path foreign = temp("foreign.hmm");
  testing::write_file(foreign, "not an aligner\n");
  EXPECT_TRUE(testing::is_one_error_line(run_cli({"listen", "--aligner", foreign.string()}, std::string(3200, '\0')),
                                         "foreign.hmm", 1));
  EXPECT_TRUE(
      testing::is_one_error_line(run_cli({"listen", "--input", temp("missing.wav").string()}), "missing.wav", 1));
  const fs::path not_audio = temp("not_audio.wav");
  testing::write_file(not_audio, "RIFF garbage");
  EXPECT_TRUE(testing::is_one_error_line(run_cli({"listen", "--input", not_audio.string()}), "not_audio.wav", 1));
  // The report may not overwrite the input.
  EXPECT_TRUE(testing::is_one_error_line(
      run_cli({"listen", "--input", not_audio.string(), "--report", not_audio.string()}), "not_audio.wav", 2));
  EXPECT_EQ(testing::file_contents(not_audio), "RIFF garbage");
}

}  // namespace
}  // namespace lipmotion
