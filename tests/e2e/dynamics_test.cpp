// `lipmotion train`, `generate` and `stream` on small synthetic track files written here, and how
// they fail on bad input.
#include <algorithm>
#include <cmath>
#include <random>
#include <sstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "support/test_support.hpp"

namespace lipmotion {
namespace {

namespace fs = std::filesystem;
using testing::file_contents;
using ::testing::HasSubstr;
using testing::is_one_error_line;
using testing::run_cli;
using testing::write_file;

const std::vector<std::string> kPhones = {"SIL", "AA", "B", "IY", "M", "S", "T", "UW"};

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

class DynamicsCommands : public testing::TempDirTest {
 protected:
  // Tracks of a 3-dimensional linear system driven by a few phones, 25 fps.
  void write_tracks(const fs::path& dir, int count) {
    fs::create_directories(dir);
    std::mt19937_64 rng(1);
    std::normal_distribution<double> noise(0.0, 0.05);
    std::uniform_int_distribution<int> phone(1, static_cast<int>(kPhones.size()) - 1), duration(2, 6);
    for (int i = 0; i < count; ++i) {
      std::ostringstream out;
      out << "# fps=25\nframe,t,phone,y0,y1,y2\n";
      std::vector<int> phones(5, 0);
      while (phones.size() < 60) phones.insert(phones.end(), static_cast<std::size_t>(duration(rng)), phone(rng));
      phones.resize(66, 0);
      double x[3] = {0.0, 0.0, 0.0};
      for (std::size_t t = 0; t < phones.size(); ++t) {
        out << t << ',' << static_cast<double>(t) / 25.0 << ',' << kPhones[static_cast<std::size_t>(phones[t])];
        for (int k = 0; k < 3; ++k) {
          x[k] = 0.7 * x[k] + 0.3 * std::sin(phones[t] * (k + 1));
          out << ',' << x[k] + noise(rng);
        }
        out << '\n';
      }
      write_file(dir / ("clip" + std::to_string(i) + ".track.csv"), out.str());
    }
  }
  void SetUp() override {
    TempDirTest::SetUp();
    write_tracks(temp("tracks"), 25);
    // 2 s of labels, in the three input forms.
    write_file(temp("new.lab"),
               "0 3000000 SIL\n3000000 6000000 AA\n6000000 9000000 M\n9000000 14000000 IY\n14000000 20000000 SIL\n");
    write_file(
        temp("new.json"),
        R"({"audio": "x.wav", "duration": 2.0, "words": [], "phones": [{"phone": "SIL", "start": 0.0, "end": 0.3},
            {"phone": "AA", "start": 0.3, "end": 0.6}, {"phone": "M", "start": 0.6, "end": 0.9},
            {"phone": "IY", "start": 0.9, "end": 1.4}, {"phone": "SIL", "start": 1.4, "end": 2.0}]})");
  }
  std::string train(const std::string& kind, std::vector<std::string> extra = {}) {
    const std::string model = temp(kind + ".json").string();
    std::vector<std::string> args{"train", "--model", kind, temp("tracks").string(), "-o", model};
    args.insert(args.end(), extra.begin(), extra.end());
    const auto r = run_cli(args);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return model;
  }
};

TEST_F(DynamicsCommands, TrainAndGenerateEveryKind) {
  for (const std::string kind : {"dpds", "slds", "brand", "hmm", "arhmm"}) {
    const std::string model = train(kind);
    for (const auto& [option, file] :
         std::vector<std::pair<std::string, std::string>>{{"--labels", "new.lab"}, {"--alignment", "new.json"}}) {
      const fs::path out = temp(kind + option.substr(2) + ".track.csv");
      const auto r =
          run_cli({"generate", "--model", model, option, temp(file).string(), "--fps", "25", "-o", out.string()});
      ASSERT_EQ(r.exit_code, 0) << kind << r.err;
      const auto lines = lines_of(file_contents(out));
      ASSERT_GE(lines.size(), 52u) << kind;
      EXPECT_EQ(lines[0], "# fps=25");
      const auto header = std::find(lines.begin(), lines.end(), "frame,t,phone,y0,y1,y2");
      ASSERT_NE(header, lines.end());
      const auto first = header - lines.begin() + 1;
      ASSERT_EQ(lines.size() - static_cast<std::size_t>(first), 50u) << kind;  // 2 s at 25 fps
      // Voting: frame 7 [0.28, 0.32) is mostly SIL, frame 8 [0.32, 0.36) is AA.
      EXPECT_THAT(lines[static_cast<std::size_t>(first) + 7], ::testing::StartsWith("7,0.28")) << kind;
      EXPECT_THAT(lines[static_cast<std::size_t>(first) + 7], HasSubstr(",SIL,"));
      EXPECT_THAT(lines[static_cast<std::size_t>(first) + 8], HasSubstr(",AA,"));
    }
    // Both label forms describe the same phones: the same frames.
    const auto from_lab = lines_of(file_contents(temp(kind + "labels.track.csv")));
    const auto from_json = lines_of(file_contents(temp(kind + "alignment.track.csv")));
    EXPECT_TRUE(std::equal(from_lab.end() - 50, from_lab.end(), from_json.end() - 50)) << kind;
  }
}

TEST_F(DynamicsCommands, GenerateFromATrackUsesItsPhonesAndRate) {
  const std::string model = train("dpds");
  const fs::path out = temp("again.track.csv");
  const auto r = run_cli(
      {"generate", "--model", model, "--track", (temp("tracks") / "clip3.track.csv").string(), "-o", out.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto in_lines = lines_of(file_contents(temp("tracks") / "clip3.track.csv"));
  const auto out_lines = lines_of(file_contents(out));
  constexpr std::size_t kAddedMetadata = 3;  // model, kind, labels (no residual process: no seed)
  ASSERT_EQ(out_lines.size(), in_lines.size() + kAddedMetadata);
  // Same frame and phone columns.
  const auto column = [](const std::string& line, int index) {
    std::istringstream in(line);
    std::string field;
    for (int i = 0; i <= index; ++i) std::getline(in, field, ',');
    return field;
  };
  for (std::size_t i = 2; i < in_lines.size(); ++i) {
    EXPECT_EQ(column(out_lines[i + kAddedMetadata], 0), column(in_lines[i], 0));
    EXPECT_EQ(column(out_lines[i + kAddedMetadata], 2), column(in_lines[i], 2));
  }
}

TEST_F(DynamicsCommands, TheResidualProcessIsSeededAndOneFlagAway) {
  const std::string model = train("dpds", {"--residual-process"});
  const auto run = [&](std::vector<std::string> extra, const std::string& name) {
    std::vector<std::string> args{"generate", "--model", model, "--labels",         temp("new.lab").string(),
                                  "--fps",    "25",      "-o",  temp(name).string()};
    args.insert(args.end(), extra.begin(), extra.end());
    const auto r = run_cli(args);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return file_contents(temp(name));
  };
  EXPECT_EQ(run({"--seed", "4"}, "a.track.csv"), run({"--seed", "4"}, "b.track.csv"));
  EXPECT_NE(run({"--seed", "4"}, "a.track.csv"), run({"--seed", "5"}, "c.track.csv"));
  const std::string smooth = run({"--no-residual"}, "smooth.track.csv");
  EXPECT_NE(smooth, run({}, "full.track.csv"));
  EXPECT_NE(smooth, run({"--plain"}, "plain.track.csv"));
  // The motion filter's live form, with the same residual draw.
  const std::string live = run({"--live", "--seed", "4"}, "live.track.csv");
  EXPECT_NE(live, run({"--seed", "4"}, "a.track.csv"));
  EXPECT_NE(live, smooth);
  EXPECT_NE(live.find("residual_seed"), std::string::npos);
  // A model trained without the process (the default) generates its smooth path.
  const std::string without = train("dpds");
  const auto r = run_cli({"generate", "--model", without, "--labels", temp("new.lab").string(), "--fps", "25", "-o",
                          temp("without.track.csv").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(file_contents(temp("without.track.csv")).find("residual_seed"), std::string::npos);
  for (const std::vector<std::string>& bad :
       {std::vector<std::string>{"--plain", "--no-residual"}, std::vector<std::string>{"--plain", "--seed", "3"},
        std::vector<std::string>{"--live", "--plain"}, std::vector<std::string>{"--live", "--no-residual"}}) {
    std::vector<std::string> args{"generate",
                                  "--model",
                                  model,
                                  "--labels",
                                  temp("new.lab").string(),
                                  "--fps",
                                  "25",
                                  "-o",
                                  temp("bad.track.csv").string()};
    args.insert(args.end(), bad.begin(), bad.end());
    EXPECT_EQ(run_cli(args).exit_code, 2) << bad.front() << " " << bad.back();
  }
}

TEST_F(DynamicsCommands, SamplingIsReproducibleBySeed) {
  const std::string model = train("slds");
  const auto run = [&](const std::string& seed, const std::string& name) {
    const auto r = run_cli({"generate", "--model", model, "--labels", temp("new.lab").string(), "--fps", "25",
                            "--sample", "--seed", seed, "-o", temp(name).string()});
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return file_contents(temp(name));
  };
  EXPECT_EQ(run("4", "a.track.csv"), run("4", "b.track.csv"));
  EXPECT_NE(run("4", "a.track.csv"), run("5", "c.track.csv"));
}

TEST_F(DynamicsCommands, StreamWritesTheSameFramesAsGenerate) {
  const std::string labels = "0.0 0.3 SIL\n# a comment\n0.3 0.6 AA\n\n0.6 0.9 M\n0.9 1.4 IY\n1.4 2.0 SIL\n";
  for (const std::string kind : {"dpds", "brand", "hmm"}) {
    const std::string model = train(kind);
    const auto g = run_cli({"generate", "--model", model, "--alignment", temp("new.json").string(), "--fps", "25", "-o",
                            temp(kind + ".track.csv").string()});
    ASSERT_EQ(g.exit_code, 0) << g.err;
    std::vector<std::string> args{"stream", "--model", model, "--fps", "25"};
    if (kind == "brand") args.insert(args.end(), {"--lookahead", "60"});  // longer than the input: exact
    const auto s = run_cli(args, labels);
    ASSERT_EQ(s.exit_code, 0) << s.err;
    const auto streamed = lines_of(s.out);
    const auto generated = lines_of(file_contents(temp(kind + ".track.csv")));
    ASSERT_EQ(streamed.size(), 53u);  // fps, model, header, 50 frames
    // Frame rows are identical.
    EXPECT_TRUE(std::equal(streamed.end() - 50, streamed.end(), generated.end() - 50)) << kind;
  }
}

TEST_F(DynamicsCommands, BadInputIsOneClearErrorAndLeavesNothing) {
  const std::string model = train("dpds");
  const fs::path out_dir = temp("out");
  fs::create_directories(out_dir);
  const std::string out = (out_dir / "x.json").string();
  const std::string tracks = temp("tracks").string();
  // `lipmotion train --model KIND INPUT -o out EXTRA…` fails with one line holding `part`.
  const auto train_fails = [&](const std::string& kind, const std::string& input, std::vector<std::string> extra,
                               const std::string& part, int code) {
    std::vector<std::string> args = {"train", "--model", kind, input, "-o", out};
    args.insert(args.end(), extra.begin(), extra.end());
    return is_one_error_line(run_cli(args), part, code);
  };
  EXPECT_TRUE(train_fails("dpds", temp("none.track.csv").string(), {}, "none.track.csv", 1));
  write_file(temp("nan.track.csv"), "# fps=25\nframe,t,phone,y0,y1,y2\n0,0,SIL,1,2,nan\n1,0.04,SIL,1,2,3\n");
  EXPECT_TRUE(train_fails("dpds", temp("nan.track.csv").string(), {}, "nan.track.csv", 1));
  fs::create_directories(temp("mixed"));
  fs::copy_file(temp("tracks") / "clip0.track.csv", temp("mixed") / "a.track.csv");
  write_file(temp("mixed") / "b.track.csv", "# fps=25\nframe,t,phone,y0,y1\n0,0,SIL,1,2\n1,0.04,SIL,1,2\n");
  EXPECT_TRUE(train_fails("dpds", temp("mixed").string(), {}, "b.track.csv: track has 2 features", 1));
  EXPECT_TRUE(train_fails("lstm", tracks, {}, "unknown model kind", 2));
  EXPECT_TRUE(train_fails("hmm", tracks, {"--full-covariance"}, "brand only", 2));
  const std::string input = (temp("tracks") / "clip0.track.csv").string();
  EXPECT_TRUE(is_one_error_line(run_cli({"train", "--model", "hmm", input, "-o", input}), "overwrite an input", 2));
  EXPECT_TRUE(train_fails("hmm", tracks, {"--iterations", "0"}, "--iterations", 2));
  EXPECT_TRUE(train_fails("dpds", tracks, {"--regularisation", "-1"}, "--regularisation must lie in [0, 1e6]", 2));
  EXPECT_TRUE(train_fails("dpds", tracks, {"--regularisation", "nan"}, "--regularisation", 2));
  EXPECT_TRUE(
      train_fails("hmm", tracks, {"--motion-acceleration", "0"}, "--motion-acceleration must lie in (0, 3]", 2));
  EXPECT_TRUE(train_fails("hmm", tracks, {"--motion-variance", "-1"}, "--motion-variance must lie in [0, 3]", 2));
  EXPECT_TRUE(testing::list_files(out_dir).empty());

  const std::string track_out = (out_dir / "x.track.csv").string();
  const std::string labels = temp("new.lab").string();
  write_file(temp("broken.json"), "{\"format\": \"lipmotion-dynamics\", \"kind\": \"dpds\", \"version\": 1");
  EXPECT_TRUE(is_one_error_line(run_cli({"generate", "--model", temp("broken.json").string(), "--labels", labels,
                                         "--fps", "25", "-o", track_out}),
                                "broken.json: not a lipmotion model file", 1));
  EXPECT_TRUE(
      is_one_error_line(run_cli({"generate", "--model", model, "--labels", labels, "--track", input, "-o", track_out}),
                        "exactly one of", 2));
  EXPECT_TRUE(
      is_one_error_line(run_cli({"generate", "--model", model, "--labels", labels, "-o", track_out}), "--fps", 2));
  write_file(temp("gap.lab"), "0 3000000 SIL\n6000000 9000000 AA\n");
  EXPECT_TRUE(is_one_error_line(
      run_cli({"generate", "--model", model, "--labels", temp("gap.lab").string(), "--fps", "25", "-o", track_out}),
      "gap.lab: frame 8 (t = 0.320 s) has no phone", 1));
  write_file(temp("wide.track.csv"), "# fps=25\nframe,t,phone,y0\n0,0,SIL,1\n");
  EXPECT_TRUE(testing::list_files(out_dir).empty());

  const auto bad_line = run_cli({"stream", "--model", model, "--fps", "25"}, "0 0.3 SIL\n0.3 oops AA\n");
  EXPECT_EQ(bad_line.exit_code, 1);
  EXPECT_THAT(bad_line.err, HasSubstr("stdin line 2: expected 'START END PHONE'"));
  const auto overlap = run_cli({"stream", "--model", model, "--fps", "25"}, "0 0.3 SIL\n0.2 0.5 AA\n");
  EXPECT_THAT(overlap.err, HasSubstr("stdin line 2: phone interval starting at 0.2 s overlaps"));
  EXPECT_TRUE(is_one_error_line(run_cli({"stream", "--model", model, "--fps", "25", "--lookahead", "5"}, ""),
                                "brand models only", 2));
}

}  // namespace
}  // namespace lipmotion
