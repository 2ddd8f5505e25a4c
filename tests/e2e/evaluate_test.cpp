// `lipmotion evaluate` on small synthetic tracks drawn here from a known DPDS (a deterministic
// process per phone seen through output noise), and how it fails on bad input.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <map>
#include <random>
#include <set>
#include <sstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "support/test_support.hpp"

namespace lipmotion {
namespace {

namespace fs = std::filesystem;
using testing::file_contents;
using ::testing::HasSubstr;
using testing::is_one_error_line;
using testing::run_cli;
using testing::write_file;

const std::vector<std::string> kPhones = {"SIL", "AA", "B", "IY", "M", "S", "T", "UW", "F", "OW"};
constexpr int kDim = 4;

// One sequence of a DPDS: x_1 = μ_π, x_t = a_π x_{t−1} + ν_π (diagonal), y_t = x_t + N(0, 0.1²).
struct Dpds {
  std::vector<std::array<double, kDim>> a, mu, nu;
  explicit Dpds(std::mt19937_64& rng) {
    std::uniform_real_distribution<double> transition(0.5, 0.95);
    std::normal_distribution<double> normal(0.0, 1.0);
    for (std::size_t p = 0; p < kPhones.size(); ++p) {
      a.emplace_back(), mu.emplace_back(), nu.emplace_back();
      for (int k = 0; k < kDim; ++k) a[p][k] = transition(rng), mu[p][k] = normal(rng), nu[p][k] = normal(rng);
    }
  }
  std::string track(std::mt19937_64& rng, int dim = kDim, int fps = 25) const {
    std::uniform_int_distribution<int> phone(1, static_cast<int>(kPhones.size()) - 1), duration(2, 7), pause(3, 8);
    std::normal_distribution<double> noise(0.0, 0.1);
    std::vector<std::size_t> phones(static_cast<std::size_t>(pause(rng)), 0);
    while (phones.size() < 70) phones.insert(phones.end(), static_cast<std::size_t>(duration(rng)), phone(rng));
    phones.resize(75, 0);
    std::ostringstream out;
    out << "# fps=" << fps << "\nframe,t,phone";
    for (int k = 0; k < dim; ++k) out << ",y" << k;
    out << '\n';
    std::array<double, kDim> x{};
    for (std::size_t t = 0; t < phones.size(); ++t) {
      const std::size_t p = phones[t];
      out << t << ',' << static_cast<double>(t) / fps << ',' << kPhones[p];
      for (int k = 0; k < dim; ++k) {
        x[k] = t == 0 ? mu[p][k] : a[p][k] * x[k] + nu[p][k];
        out << ',' << x[k] + noise(rng);
      }
      out << '\n';
    }
    return out.str();
  }
};

// summary.csv as {model: {metric: {mean, ci_low, ci_high}}}.
std::map<std::string, std::map<std::string, std::array<double, 3>>> read_summary(const fs::path& file) {
  std::map<std::string, std::map<std::string, std::array<double, 3>>> summary;
  std::istringstream in(file_contents(file));
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "model,metric,mean,ci_low,ci_high");
  while (std::getline(in, line)) {
    std::istringstream fields(line);
    std::string model, metric, value;
    std::getline(fields, model, ',');
    std::getline(fields, metric, ',');
    std::array<double, 3> numbers{};
    for (double& number : numbers) {
      std::getline(fields, value, ',');
      number = std::stod(value);
    }
    summary[model][metric] = numbers;
  }
  return summary;
}

bool gnuplot_installed() { return std::system("gnuplot --version > /dev/null 2>&1") == 0; }

class Evaluate : public testing::TempDirTest {
 protected:
  void SetUp() override {
    TempDirTest::SetUp();
    fs::create_directories(temp("tracks"));
    std::mt19937_64 rng(7);
    for (int i = 0; i < 20; ++i) write_file(track(i), truth_.track(rng));
  }
  fs::path track(int i) const { return temp("tracks") / ("seq" + std::to_string(100 + i) + ".track.csv"); }
  testing::CliResult evaluate(const std::vector<std::string>& extra) const {
    std::vector<std::string> args = {"-q", "evaluate", temp("tracks").string()};
    args.insert(args.end(), extra.begin(), extra.end());
    return run_cli(args);
  }
  std::mt19937_64 seed_{1};
  Dpds truth_{seed_};
};

TEST_F(Evaluate, WritesTheReportAndRanksTheTrueModelFirst) {
  const fs::path report = temp("report");
  // The paper's plain paths: the motion filter would make every model move like the data. The
  // figures are DrawsAFigurePerMeasure's.
  const auto r =
      evaluate({"--models", "dpds,slds,brand,hmm", "--folds", "3", "--plain", "--no-figures", "-o", report.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  for (const std::string name : {"report.json", "summary.csv", "differences.csv", "report.md"})
    EXPECT_TRUE(fs::is_regular_file(report / name)) << name;
  EXPECT_FALSE(fs::exists(report / "figure_l1.png")) << "--no-figures drew a figure";
  for (const auto& file : fs::directory_iterator(report))
    EXPECT_NE(file.path().filename().string()[0], '.') << "staging left";

  // Data drawn from a DPDS: the DPDS generates it far better than the mean face per phone, and
  // moves as much as the real face; the HMM's steps jump where the real face glides.
  auto summary = read_summary(report / "summary.csv");
  ASSERT_EQ(summary.size(), 4u);
  const auto& dpds = summary["dpds"];
  const auto& hmm = summary["hmm"];
  EXPECT_LT(dpds.at("l1")[0], 0.5 * hmm.at("l1")[0]);
  EXPECT_LT(dpds.at("l1")[2], hmm.at("l1")[1]) << "intervals overlap";
  EXPECT_LT(dpds.at("rms")[0], hmm.at("rms")[0]);
  EXPECT_GT(dpds.at("loglik")[0], hmm.at("loglik")[0]);
  EXPECT_NEAR(dpds.at("velocity_ratio")[0], 1.0, 0.1);
  EXPECT_GT(hmm.at("velocity_ratio")[0], 1.2);
  EXPECT_GT(dpds.at("correlation")[0], hmm.at("correlation")[0]);
  for (const auto& [model, metrics] : summary)
    for (const auto& [metric, v] : metrics) {
      EXPECT_LE(v[1], v[0]) << model << " " << metric;
      EXPECT_LE(v[0], v[2]) << model << " " << metric;
    }
  EXPECT_THAT(file_contents(report / "differences.csv"), HasSubstr("\ndpds,hmm,l1,"));
  std::istringstream differences(file_contents(report / "differences.csv"));
  for (std::string line; std::getline(differences, line);)
    if (line.rfind("dpds,hmm,l1,", 0) == 0) {
      EXPECT_TRUE(line.ends_with(",yes")) << line;
    }

  // The folds: 7, 7 and 6 test sequences that together are the 20, each fold's scores pooled
  // from its sequences' frames.
  const auto json = nlohmann::json::parse(file_contents(report / "report.json"));
  EXPECT_EQ(json["design"]["method"], "k-fold");
  ASSERT_EQ(json["folds"].size(), 3u);
  std::set<std::string> tested;
  std::vector<std::size_t> sizes;
  for (const auto& fold : json["folds"]) {
    sizes.push_back(fold["test"].size());
    for (const auto& id : fold["test"]) EXPECT_TRUE(tested.insert(id.get<std::string>()).second);
    EXPECT_EQ(fold["train_sequences"].get<std::size_t>() + fold["test"].size(), 20u);
    const auto& dpds_fold = fold["models"]["dpds"];
    ASSERT_EQ(dpds_fold["sequences"].size(), fold["test"].size());
    double max_linf = 0.0;
    for (const auto& s : dpds_fold["sequences"]) max_linf = std::max(max_linf, s["linf"].get<double>());
    EXPECT_DOUBLE_EQ(dpds_fold["linf"].get<double>(), max_linf);
    EXPECT_EQ(dpds_fold["feature_correlations"].size(), static_cast<std::size_t>(kDim));
  }
  EXPECT_EQ(sizes, (std::vector<std::size_t>{7, 7, 6}));
  EXPECT_EQ(tested.size(), 20u);
  // The discriminator, on all features and through each window measure alone.
  for (const std::string model : {"dpds", "slds", "brand", "hmm"}) {
    const auto& told = json["discriminator"][model];
    ASSERT_TRUE(told.contains("all_features")) << model;
    ASSERT_EQ(told["by_measure"].size(), 6u) << model;
    for (const std::string measure :
         {"velocity", "acceleration", "deviation", "band_below_2hz", "band_2_to_5hz", "band_above_5hz"}) {
      const double auc = told["by_measure"][measure]["auc"].get<double>();
      EXPECT_GE(auc, 0.0) << model << " " << measure;
      EXPECT_LE(auc, 1.0) << model << " " << measure;
    }
  }
  const std::string md = file_contents(report / "report.md");
  EXPECT_THAT(md, HasSubstr("3-fold cross-validation"));
  EXPECT_THAT(md, HasSubstr("| dpds |"));
  EXPECT_THAT(md, HasSubstr("| model | velocity | acceleration | deviation | band_below_2hz |"));
}

TEST_F(Evaluate, DrawsAFigurePerMeasure) {
  if (!gnuplot_installed()) GTEST_SKIP() << "gnuplot is not installed (scripts/setup installs it)";
  const fs::path report = temp("report");
  const auto r = evaluate({"--models", "hmm,brand", "--folds", "3", "-o", report.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  for (const std::string metric :
       {"l1", "rms", "linf", "loglik", "velocity_ratio", "acceleration_ratio", "correlation"}) {
    EXPECT_EQ(file_contents(report / ("figure_" + metric + ".png")).substr(0, 4), "\x89PNG") << metric;
    EXPECT_THAT(file_contents(report / ("figure_" + metric + ".gp")), HasSubstr("figure_" + metric + ".dat"));
    EXPECT_TRUE(fs::is_regular_file(report / ("figure_" + metric + ".dat"))) << metric;
  }
}

TEST_F(Evaluate, SameResultWithOneThreadOrTwoAndOnRerun) {
  const auto one = evaluate({"--models", "dpds,hmm", "--folds", "4", "--seed", "3", "--threads", "1", "--no-figures",
                             "-o", temp("one").string()});
  ASSERT_EQ(one.exit_code, 0) << one.err;
  const auto two = evaluate({"--models", "dpds,hmm", "--folds", "4", "--seed", "3", "--threads", "2", "--no-figures",
                             "-o", temp("two").string()});
  ASSERT_EQ(two.exit_code, 0) << two.err;
  EXPECT_EQ(file_contents(temp("one/report.json")), file_contents(temp("two/report.json")));
  EXPECT_EQ(file_contents(temp("one/summary.csv")), file_contents(temp("two/summary.csv")));
  // Another seed deals other folds.
  const auto other = evaluate({"--models", "dpds,hmm", "--folds", "4", "--no-figures", "-o", temp("one").string()});
  ASSERT_EQ(other.exit_code, 0) << other.err;
  EXPECT_NE(file_contents(temp("one/report.json")), file_contents(temp("two/report.json")));
}

TEST_F(Evaluate, FixedSplitScoresTheTestSequences) {
  std::string split = "# id role\n";
  for (int i = 0; i < 20; ++i) split += "seq" + std::to_string(100 + i) + (i % 4 == 0 ? "\ttest\n" : "\ttrain\n");
  write_file(temp("SPLIT.tsv"), split);
  const auto r = evaluate({"--models", "dpds,hmm,arhmm", "--split", temp("SPLIT.tsv").string(), "--no-figures", "-o",
                           temp("report").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto json = nlohmann::json::parse(file_contents(temp("report/report.json")));
  EXPECT_EQ(json["design"]["method"], "fixed split");
  EXPECT_EQ(json["design"]["units"], "test sequences");
  ASSERT_EQ(json["folds"].size(), 1u);
  EXPECT_EQ(json["folds"][0]["test"], (nlohmann::json{"seq100", "seq104", "seq108", "seq112", "seq116"}));
  EXPECT_EQ(json["summary"]["dpds"]["l1"]["n"], 5);
  EXPECT_LT(json["summary"]["dpds"]["l1"]["mean"].get<double>(), json["summary"]["hmm"]["l1"]["mean"].get<double>());
}

TEST_F(Evaluate, MeasuresTheMouthOpeningsWithTheTracksFaceModel) {
  // The embedded sample's real tracks, made with the shipped face model.
  const auto r = run_cli({"evaluate", (testing::sample_dir() / "tracks").string(), "--models", "dpds", "--folds", "3",
                          "--no-figures", "--no-discriminator", "--aam",
                          testing::shipped_model_file("face.aam").string(), "-o", temp("mouth").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto json = nlohmann::json::parse(file_contents(temp("mouth/report.json")));
  ASSERT_TRUE(json.contains("mouth_opening")) << json.dump();
  const auto& real = json["mouth_opening"]["real"];
  const auto& dpds = json["mouth_opening"]["dpds"];
  for (const char* kind : {"open_vowels", "bilabials", "silence"}) {
    EXPECT_GT(real[kind]["frames"].get<int>(), 50) << kind;
    EXPECT_EQ(dpds[kind]["frames"], real[kind]["frames"]) << kind;
  }
  // The speaker opens wider at open vowels than at closures or at rest, and so does the model.
  EXPECT_GT(real["open_vowels"]["mean"].get<double>(), 2 * real["bilabials"]["mean"].get<double>());
  EXPECT_GT(dpds["open_vowels"]["mean"].get<double>(), dpds["bilabials"]["mean"].get<double>());
  EXPECT_THAT(file_contents(temp("mouth/report.md")), HasSubstr("## Mouth opening"));
  // Without a face model there is no such section; tracks of another face model are refused.
  const auto plain = run_cli({"evaluate", (testing::sample_dir() / "tracks").string(), "--models", "dpds", "--folds",
                              "3", "--no-figures", "--no-discriminator", "-o", temp("no_mouth").string()});
  ASSERT_EQ(plain.exit_code, 0) << plain.err;
  EXPECT_FALSE(nlohmann::json::parse(file_contents(temp("no_mouth/report.json"))).contains("mouth_opening"));
  // The synthetic tracks of SetUp have 4 features, not the face model's parameters.
  const auto other = evaluate({"--models", "dpds", "--folds", "3", "--no-figures", "--aam",
                               testing::shipped_model_file("face.aam").string(), "-o", temp("bad").string()});
  EXPECT_TRUE(is_one_error_line(other, "features per frame but the face model face.aam has 32 parameters", 1));
}

TEST_F(Evaluate, WithoutGnuplotTheNumbersAreStillWritten) {
  const char* path = std::getenv("PATH");
  const std::string saved = path ? path : "";
  setenv("PATH", temp("no-programs-here").c_str(), 1);
  const auto r = evaluate({"--models", "dpds,hmm", "--folds", "3", "-o", temp("report").string()});
  setenv("PATH", saved.c_str(), 1);
  EXPECT_TRUE(is_one_error_line(r, "gnuplot is not installed", 1));
  EXPECT_TRUE(fs::is_regular_file(temp("report/summary.csv")));
  EXPECT_TRUE(fs::is_regular_file(temp("report/figure_l1.gp")));
  EXPECT_FALSE(fs::exists(temp("report/figure_l1.png")));
  EXPECT_THAT(file_contents(temp("report/report.md")), HasSubstr("The figures were not drawn"));
}

TEST_F(Evaluate, BadInputsAreClearErrorsAndLeaveNothing) {
  const std::string out = temp("report").string();
  const auto fails = [&](const std::vector<std::string>& args, const std::string& part, int code) {
    SCOPED_TRACE(part);
    const auto files_before = testing::list_files(temp_dir());
    EXPECT_TRUE(is_one_error_line(evaluate(args), part, code));
    EXPECT_EQ(testing::list_files(temp_dir()), files_before);
    EXPECT_FALSE(fs::exists(temp("report")));
  };
  fails({"--folds", "21", "-o", out}, "21 folds need at least 21 sequences", 1);
  fails({"--folds", "1", "-o", out}, "--folds must be at least 2", 2);
  fails({"--models", "dpds,lstm", "-o", out}, "unknown model kind 'lstm'", 2);
  fails({"--models", "dpds,dpds", "-o", out}, "twice", 2);
  fails({"--models", "hmm,brand", "--full-transition", "-o", out}, "--full-transition is available for dpds and arhmm",
        2);
  fails({"--models", "hmm", "--shared-output-noise", "-o", out}, "output noise options apply to dpds and slds", 2);
  fails({"--split", temp("tracks/seq100.track.csv").string(), "--folds", "3", "-o", out}, "excludes", 2);
  fails({"--iterations", "0", "-o", out}, "--iterations", 2);
  fails({"-o", temp("tracks/seq101.track.csv").string()}, "not a folder", 1);

  std::mt19937_64 rng(2);
  write_file(temp("tracks/wide.track.csv"), truth_.track(rng, kDim - 1));
  fails({"--folds", "3", "-o", out}, "wide.track.csv: track has 3 features per frame", 1);
  fs::remove(temp("tracks/wide.track.csv"));
  write_file(temp("tracks/fast.track.csv"), truth_.track(rng, kDim, 50));
  fails({"--folds", "3", "-o", out}, "fast.track.csv is at 50 fps", 1);
  fs::remove(temp("tracks/fast.track.csv"));
  const std::string labelled = file_contents(track(3));
  const std::size_t phone = labelled.find("\n5,0.2,") + 7;  // frame 5's phone: '-' is "no label"
  write_file(temp("tracks/unlabelled.track.csv"),
             labelled.substr(0, phone) + '-' + labelled.substr(labelled.find(',', phone)));
  fails({"--folds", "3", "-o", out}, "unlabelled.track.csv: frame 5 has no phone label", 1);
  fs::remove(temp("tracks/unlabelled.track.csv"));

  fs::create_directories(temp("empty"));
  const auto empty = run_cli({"evaluate", temp("empty").string(), "-o", out});
  EXPECT_TRUE(is_one_error_line(empty, "no *.track.csv files", 1));
  EXPECT_FALSE(fs::exists(temp("report")));
}

TEST_F(Evaluate, NeverWritesOverAnInput) {
  fs::create_directories(temp("report"));
  fs::copy_file(track(0), temp("report/summary.csv"));
  const std::string before = file_contents(temp("report/summary.csv"));
  const auto r = run_cli({"evaluate", temp("tracks").string(), temp("report/summary.csv").string(), "--folds", "3",
                          "--no-figures", "-o", temp("report").string()});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_THAT(r.err, HasSubstr("summary.csv"));
  EXPECT_EQ(file_contents(temp("report/summary.csv")), before);
}

}  // namespace
}  // namespace lipmotion
