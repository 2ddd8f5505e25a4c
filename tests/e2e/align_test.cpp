// lipmotion align / recognize / aligner train / aligner evaluate as a user runs them: the shipped
// GRID s1 model on the embedded clips (held out from its training) against their .align files,
// and every kind of bad input ending in one clear error line and no output.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <random>

#include <fmt/format.h>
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

fs::path shipped_model() { return testing::shipped_model_file("aligner.hmm"); }

struct WordTimes {
  std::string word;
  double start, end;
};

// GRID .align: `start end word` in 1/25000 s; sil and sp are not words.
std::vector<WordTimes> read_grid_words(const fs::path& path) {
  std::ifstream in(path);
  std::vector<WordTimes> words;
  double start, end;
  std::string word;
  while (in >> start >> end >> word)
    if (word != "sil" && word != "sp") words.push_back({word, start / 25000.0, end / 25000.0});
  return words;
}

class AlignCli : public testing::TempDirTest {
 protected:
  void expect_no_output() {
    EXPECT_TRUE(testing::list_files(temp_dir()).size() <= inputs_) << "a failed run left a file";
  }
  std::size_t inputs_ = 0;
};

TEST_F(AlignCli, ShippedModelAlignsEmbeddedClipsLikeTheirAlignFiles) {
  ASSERT_TRUE(fs::exists(shipped_model()));
  std::size_t boundaries = 0, within_20ms = 0, within_40ms = 0;
  for (const std::string& id : testing::sample_ids()) {
    const fs::path out = temp(id + ".json");
    const auto r = run_cli({"align", sample_video(id).string(), "--transcript", sample_align(id).string(), "--aligner",
                            shipped_model().string(), "-o", out.string()});
    ASSERT_EQ(r.exit_code, 0) << id << ": " << r.err;
    const nlohmann::json json = nlohmann::json::parse(std::ifstream(out));
    const std::vector<WordTimes> reference = read_grid_words(sample_align(id));
    ASSERT_EQ(json["words"].size(), reference.size()) << id;
    ASSERT_TRUE(json["score"].is_number());
    // An accepted transcript lies within both of the aligner's limits.
    const nlohmann::json& fit = json["transcript_fit"];
    EXPECT_LE(fit["mismatch"].get<double>(), fit["mismatch_limit"].get<double>()) << id;
    EXPECT_LE(fit["local_mismatch"].get<double>(), fit["local_mismatch_limit"].get<double>()) << id;
    // phones cover the file without gaps
    double t = 0.0;
    for (const auto& p : json["phones"]) {
      EXPECT_NEAR(p["start"].get<double>(), t, 1e-9) << id;
      t = p["end"].get<double>();
    }
    EXPECT_NEAR(t, json["duration"].get<double>(), 1e-9);
    for (std::size_t w = 0; w < reference.size(); ++w) {
      EXPECT_EQ(json["words"][w]["word"], reference[w].word);
      for (const double error : {json["words"][w]["start"].get<double>() - reference[w].start,
                                 json["words"][w]["end"].get<double>() - reference[w].end}) {
        ++boundaries;
        if (std::abs(error) <= 0.020 + 1e-9) ++within_20ms;
        if (std::abs(error) <= 0.040 + 1e-9) ++within_40ms;
      }
    }
  }
  const double fraction_20ms = static_cast<double>(within_20ms) / boundaries;
  const double fraction_40ms = static_cast<double>(within_40ms) / boundaries;
  std::printf("embedded clips: %.1f%% within 20 ms, %.1f%% within 40 ms\n", 100 * fraction_20ms, 100 * fraction_40ms);
  EXPECT_GE(fraction_20ms, 0.90);
  EXPECT_GE(fraction_40ms, 0.96);
  // The shipped model was trained within its clips' .align times, with word HMMs: its own
  // boundaries are close already, and the corrections (which new voices borrow) move few of them:
  // within 40 ms stays within a point of the uncorrected (docs/PERFORMANCE.md, "Aligner", "In the
  // test suite").
  const auto uncorrected = run_cli({"aligner", "evaluate", (sample_dir() / "video").string(), "--transcripts",
                                    (sample_dir() / "align").string(), "--aligner", shipped_model().string(),
                                    "--no-recognition", "--no-boundary-corrections", "--report",
                                    temp("plain.json").string(), "--figure", temp("plain.svg").string()});
  ASSERT_EQ(uncorrected.exit_code, 0) << uncorrected.err;
  const nlohmann::json plain = nlohmann::json::parse(std::ifstream(temp("plain.json")));
  const double plain_20ms = plain["within_20ms"].get<double>();
  // The figure's data agrees with the report: its cumulative curve at 20 ms is the same share.
  EXPECT_NE(testing::file_contents(temp("plain.svg")).find("<svg"), std::string::npos);
  EXPECT_NE(testing::file_contents(temp("plain.gp")).find("plain.dat"), std::string::npos);
  EXPECT_NE(testing::file_contents(temp("plain.dat")).find(fmt::format("\n20 {:.3f} ", 100 * plain_20ms)),
            std::string::npos)
      << plain_20ms;
  std::printf("embedded clips without boundary corrections: %.1f%% within 20 ms\n", 100 * plain_20ms);
  EXPECT_GE(plain_20ms, 0.90);
  EXPECT_NEAR(fraction_40ms, plain["within_40ms"].get<double>(), 0.01);
  // The shipped model puts word boundaries at their posterior medians before correcting them;
  // from the Viterbi path instead, fewer fall within 40 ms (docs/PERFORMANCE.md, "Aligner").
  const auto viterbi =
      run_cli({"aligner", "evaluate", (sample_dir() / "video").string(), "--transcripts",
               (sample_dir() / "align").string(), "--aligner", shipped_model().string(), "--no-recognition",
               "--no-posterior-boundaries", "--report", temp("viterbi.json").string()});
  ASSERT_EQ(viterbi.exit_code, 0) << viterbi.err;
  const double viterbi_40ms = nlohmann::json::parse(std::ifstream(temp("viterbi.json")))["within_40ms"].get<double>();
  std::printf("embedded clips with Viterbi boundaries: %.1f%% within 40 ms\n", 100 * viterbi_40ms);
  EXPECT_GT(fraction_40ms, viterbi_40ms + 0.01);
}

TEST_F(AlignCli, GuessesWordsInNoLexiconWithEspeak) {
  // "soonish" is in no lexicon: eSpeak NG's guess S UW N IH SH is used, and the user is told.
  const auto r = run_cli({"align", sample_video("bbie9s").string(), "--text", "bin blue in e nine soonish", "--aligner",
                          shipped_model().string(), "-o", temp("guessed.json").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("warning: 'soonish' is in no lexicon: guessed as S UW N IH SH"), std::string::npos) << r.err;
  const nlohmann::json json = nlohmann::json::parse(std::ifstream(temp("guessed.json")));
  ASSERT_EQ(json["words"].size(), 6u);
  std::string phones;
  for (const auto& p : json["words"][5]["phones"]) phones += p["phone"].get<std::string>() + " ";
  EXPECT_EQ(phones, "S UW N IH SH ");
  // Training too: a corpus whose transcripts hold the word trains with the guess.
  const fs::path corpus = temp("corpus");
  fs::create_directories(corpus);
  for (const char* id : {"bbie9s", "bbir7s", "bgig7s"})
    fs::copy_file(sample_video(id), corpus / (std::string(id) + ".mpg"));
  testing::write_file(corpus / "bbie9s.txt", "bin blue in e nine soonish\n");
  testing::write_file(corpus / "bbir7s.txt", "bin blue in r seven soon\n");
  testing::write_file(corpus / "bgig7s.txt", "bin green in g seven soon\n");
  const auto trained = run_cli({"aligner", "train", corpus.string(), "-o", temp("guess.hmm").string()});
  ASSERT_EQ(trained.exit_code, 0) << trained.err;
  EXPECT_NE(trained.err.find("'soonish' is in no lexicon"), std::string::npos) << trained.err;
  const auto strict =
      run_cli({"aligner", "train", corpus.string(), "--strict-lexicon", "-o", temp("strict.hmm").string()});
  EXPECT_EQ(strict.exit_code, 1);
  EXPECT_NE(strict.err.find("unknown words in the transcripts: soonish"), std::string::npos) << strict.err;
  EXPECT_FALSE(fs::exists(temp("strict.hmm")));
}

TEST_F(AlignCli, AlignsACorpusInOneRunAsClipByClip) {
  const fs::path out = temp("aligned");
  const auto r =
      run_cli({"align", (sample_dir() / "video").string(), "--transcripts", (sample_dir() / "align").string(),
               "--aligner", shipped_model().string(), "-o", out.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::vector<std::string> ids = testing::sample_ids();
  EXPECT_NE(r.out.find(fmt::format("aligned {} of {} clips", ids.size(), ids.size())), std::string::npos) << r.out;
  EXPECT_EQ(testing::list_files(out).size(), ids.size());
  // The same alignment as `align` of the one clip, byte for byte.
  const auto one =
      run_cli({"align", sample_video(ids.front()).string(), "--transcript", sample_align(ids.front()).string(),
               "--aligner", shipped_model().string(), "-o", temp("one.json").string()});
  ASSERT_EQ(one.exit_code, 0) << one.err;
  EXPECT_EQ(testing::file_contents(out / (ids.front() + ".json")), testing::file_contents(temp("one.json")));
}

TEST_F(AlignCli, CorpusRunWritesWhatItCanAndNamesTheRefusedClips) {
  // Two clips beside their transcripts: one right, one another sentence of the grammar.
  const fs::path corpus = temp("corpus");
  fs::create_directories(corpus);
  fs::copy_file(sample_video("bbie9s"), corpus / "bbie9s.mpg");
  fs::copy_file(sample_video("bbir7s"), corpus / "bbir7s.mpg");
  fs::copy_file(sample_align("bbir7s"), corpus / "bbir7s.align");
  testing::write_file(corpus / "bbie9s.txt", "place green with q seven again\n");
  const auto r = run_cli({"align", corpus.string(), "--format", "lab", "-o", temp("labs").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("lipmotion: error: 1 of 2 clips could not be aligned (bbie9s"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("warning: bbie9s"), std::string::npos) << r.err;
  EXPECT_TRUE(fs::exists(temp("labs") / "bbir7s.lab"));
  EXPECT_FALSE(fs::exists(temp("labs") / "bbie9s.lab"));
  // Alignment transcripts are inputs: a run that would write over them writes nothing.
  testing::write_file(corpus / "bbie9s.txt", "bin blue in e nine soon\n");
  const auto json_in = run_cli({"labels", (corpus / "bbir7s.align").string(), "-o", (corpus / "bbir7s.json").string()});
  ASSERT_EQ(json_in.exit_code, 0) << json_in.err;
  fs::remove(corpus / "bbir7s.align");
  const std::string before = testing::file_contents(corpus / "bbir7s.json");
  const auto over = run_cli({"align", corpus.string(), "-o", corpus.string()});
  EXPECT_EQ(over.exit_code, 2) << over.err;
  EXPECT_NE(over.err.find("overwrite an input"), std::string::npos) << over.err;
  EXPECT_EQ(testing::file_contents(corpus / "bbir7s.json"), before);
  EXPECT_FALSE(fs::exists(corpus / "bbie9s.json"));
  EXPECT_EQ(run_cli({"align", corpus.string(), "--text", "bin", "-o", temp("x").string()}).exit_code, 2);
  EXPECT_EQ(run_cli({"align", corpus.string(), "--format", "wav", "-o", temp("x").string()}).exit_code, 2);
}

TEST_F(AlignCli, WritesLabAndTextGridAndTakesTextAndDefaultModel) {
  const std::string id = "bbie9s";
  const auto lab =
      run_cli({"align", sample_video(id).string(), "--text", "bin blue in e nine soon", "-o", temp("a.lab").string()});
  ASSERT_EQ(lab.exit_code, 0) << lab.err;
  std::ifstream in(temp("a.lab"));
  std::string first;
  std::getline(in, first);
  EXPECT_EQ(first.rfind("0 ", 0), 0u) << first;
  EXPECT_NE(first.find("SIL"), std::string::npos);
  const auto grid = run_cli({"align", sample_video(id).string(), "--text", "Bin blue, in E nine soon!", "--aligner",
                             shipped_model().string(), "-o", temp("a.TextGrid").string()});
  ASSERT_EQ(grid.exit_code, 0) << grid.err;
  const std::string text = [&] {
    std::ifstream f(temp("a.TextGrid"));
    return std::string(std::istreambuf_iterator<char>(f), {});
  }();
  EXPECT_NE(text.find("\"words\""), std::string::npos);
  EXPECT_NE(text.find("\"soon\""), std::string::npos);
  const auto verbose = run_cli({"--verbose", "align", sample_video(id).string(), "--text", "bin blue in e nine soon",
                                "-o", temp("b.json").string()});
  EXPECT_NE(verbose.err.find("score"), std::string::npos) << verbose.err;
}

TEST_F(AlignCli, RecognizeWritesPhonesWithoutWords) {
  const auto r = run_cli({"recognize", sample_video("lwir2n").string(), "--aligner", shipped_model().string(), "-o",
                          temp("r.json").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json json = nlohmann::json::parse(std::ifstream(temp("r.json")));
  EXPECT_TRUE(json["words"].empty());
  std::vector<std::string> phones;
  for (const auto& p : json["phones"]) phones.push_back(p["phone"]);
  ASSERT_GE(phones.size(), 10u);
  EXPECT_EQ(phones.front(), "SIL");
  EXPECT_EQ(phones.back(), "SIL");
  // "lay white in r two now": the recogniser finds most of L EY W AY T IH N AA R T UW N AW.
  const std::string joined = [&] {
    std::string s;
    for (const auto& p : phones) s += p + " ";
    return s;
  }();
  EXPECT_NE(joined.find("W AY T"), std::string::npos) << joined;
}

TEST_F(AlignCli, BadInputsAreClearErrors) {
  const std::string video = sample_video("bbie9s").string();
  const std::string model = shipped_model().string();
  const std::string out = temp("out.json").string();
  EXPECT_TRUE(testing::is_one_error_line(
      run_cli({"align", video, "--text", "bin blue", "--aligner", temp("missing.hmm").string(), "-o", out}),
      "missing.hmm", 1));
  std::ofstream(temp("corrupt.hmm")) << "LIPMOTION-ALIGNER\n garbage";
  std::ofstream(temp("foreign.hmm")) << "{\"not\": \"a model\"}";
  std::ofstream(temp("empty.txt")) << "  \n";
  testing::write_wav(temp("silence.wav"), std::vector<std::int16_t>(48000, 0));
  std::mt19937 rng(1);
  std::normal_distribution<double> hiss(0.0, 30.0);
  std::vector<std::int16_t> noise(48000);
  for (auto& s : noise) s = static_cast<std::int16_t>(hiss(rng));
  testing::write_wav(temp("hiss.wav"), noise);
  inputs_ = testing::list_files(temp_dir()).size();
  EXPECT_TRUE(testing::is_one_error_line(
      run_cli({"align", video, "--text", "bin blue", "--aligner", temp("corrupt.hmm").string(), "-o", out}),
      "corrupt.hmm", 1));
  EXPECT_TRUE(testing::is_one_error_line(
      run_cli({"align", video, "--text", "bin blue", "--aligner", temp("foreign.hmm").string(), "-o", out}),
      "not a lipmotion aligner model", 1));
  EXPECT_TRUE(testing::is_one_error_line(
      run_cli({"align", video, "--transcript", temp("empty.txt").string(), "--aligner", model, "-o", out}), "no words",
      1));
  EXPECT_TRUE(testing::is_one_error_line(run_cli({"align", video, "--text", "bin blue qzxvw in e florbt",
                                                  "--strict-lexicon", "--aligner", model, "-o", out}),
                                         "unknown words: qzxvw, florbt", 1));
  std::string long_text;
  for (int i = 0; i < 40; ++i) long_text += "place green with q seven again ";
  EXPECT_TRUE(testing::is_one_error_line(run_cli({"align", video, "--text", long_text, "--aligner", model, "-o", out}),
                                         "too long", 1));
  // Fits the frames, but is not what was said: another sentence of the same grammar.
  EXPECT_TRUE(testing::is_one_error_line(
      run_cli({"align", video, "--text", "place green with q seven again", "--aligner", model, "-o", out}),
      "does not match the audio", 1));
  for (const char* silent : {"silence.wav", "hiss.wav"})
    EXPECT_TRUE(testing::is_one_error_line(
        run_cli({"align", temp(silent).string(), "--text", "bin blue in e nine soon", "--aligner", model, "-o", out}),
        "no speech", 1));
  EXPECT_TRUE(testing::is_one_error_line(run_cli({"align", video, "--text", "bin", "--aligner", model, "-o", video}),
                                         "overwrite an input", 2));
  EXPECT_TRUE(testing::is_one_error_line(run_cli({"align", video, "--text", "bin", "--aligner", model, "-o", model}),
                                         "overwrite an input", 2));
  EXPECT_TRUE(testing::is_one_error_line(
      run_cli({"align", video, "--text", "bin", "--aligner", model, "-o", temp("x.align").string()}),
      ".json, .lab or .TextGrid", 2));
  EXPECT_EQ(run_cli({"align", video, "--aligner", model, "-o", out}).exit_code, 2);  // no words at all
  EXPECT_TRUE(testing::is_one_error_line(
      run_cli({"recognize", temp("nothing.mpg").string(), "--aligner", model, "-o", out}), "nothing.mpg", 1));
  EXPECT_TRUE(testing::is_one_error_line(
      run_cli({"aligner", "train", temp("nowhere").string(), "-o", temp("m.hmm").string()}), "nowhere", 1));
  const auto bad_scale =
      run_cli({"aligner", "train", video, "--posterior-boundary-scale", "-1", "-o", temp("m.hmm").string()});
  EXPECT_TRUE(testing::is_one_error_line(bad_scale, "posterior boundary scale must be 0 to 1", 2));
  EXPECT_TRUE(testing::is_one_error_line(
      run_cli({"aligner", "evaluate", video, "--transcripts", (sample_dir() / "align").string(), "--aligner", model,
               "--figure", temp("errors.pdf").string()}),
      ".png or .svg", 2));
  expect_no_output();
}

TEST_F(AlignCli, AnEvaluationThatAlignsNothingIsAnError) {
  // Each clip's reference is the next clip's sentence: the shipped model refuses all three.
  const std::vector<std::string> ids = testing::sample_ids();
  fs::create_directories(temp("wrong"));
  std::vector<std::string> args = {"aligner", "evaluate"};
  for (std::size_t i = 0; i < 3; ++i) {
    fs::copy_file(sample_align(ids[i + 1]), temp("wrong") / (ids[i] + ".align"));
    args.push_back(sample_video(ids[i]).string());
  }
  args.insert(args.end(),
              {"--transcripts", temp("wrong").string(), "--aligner", shipped_model().string(), "--no-recognition"});
  const auto result = run_cli(args);
  EXPECT_TRUE(testing::is_one_error_line(result, "aligned none of the 3 clips", 1));
  EXPECT_EQ(result.out, "");
  EXPECT_EQ(result.err.find("inf"), std::string::npos) << result.err;
}

// Twenty embedded clips for training through a split file, the other ten held out.
class AlignTraining : public testing::TempDirTest {
 protected:
  void SetUp() override {
    testing::TempDirTest::SetUp();
    std::ofstream split(temp("split.tsv"));
    const std::vector<std::string> ids = testing::sample_ids();
    for (std::size_t i = 0; i < ids.size(); ++i) split << ids[i] << '\t' << (i < 20 ? "train" : "test") << '\n';
  }
  testing::CliResult train(const fs::path& model, std::vector<std::string> options, bool verbose = false) {
    std::vector<std::string> args = {"aligner",
                                     "train",
                                     (sample_dir() / "video").string(),
                                     "--transcripts",
                                     (sample_dir() / "align").string(),
                                     "--split",
                                     temp("split.tsv").string(),
                                     "--role",
                                     "train",
                                     "--mixtures",
                                     "1",
                                     "--flat-iterations",
                                     "4",
                                     "-o",
                                     model.string()};
    args.insert(args.end(), options.begin(), options.end());
    if (verbose) args.insert(args.begin(), "--verbose");
    return run_cli(args);
  }
  testing::CliResult evaluate(const fs::path& model) {
    return run_cli({"aligner", "evaluate", (sample_dir() / "video").string(), "--transcripts",
                    (sample_dir() / "align").string(), "--split", temp("split.tsv").string(), "--role", "test",
                    "--aligner", model.string(), "--report", temp("report.json").string(),
                    // a model from 20 clips generalises poorly: do not refuse its alignments
                    "--mismatch-threshold", "20"});
  }
  // Trains on the 20 'train' clips with ID.txt transcripts (their .align words, no times).
  testing::CliResult train_on_plain_text(const fs::path& model, const std::vector<std::string>& options) {
    if (!fs::exists(temp("txt"))) {
      fs::create_directories(temp("txt"));
      for (const std::string& id : testing::sample_ids()) {
        std::ofstream txt(temp("txt") / (id + ".txt"));
        for (const WordTimes& w : read_grid_words(sample_align(id))) txt << w.word << ' ';
      }
    }
    std::vector<std::string> args = {"aligner",
                                     "train",
                                     (sample_dir() / "video").string(),
                                     "--transcripts",
                                     temp("txt").string(),
                                     "--split",
                                     temp("split.tsv").string(),
                                     "--role",
                                     "train",
                                     "--mixtures",
                                     "1",
                                     "--flat-iterations",
                                     "2",
                                     "-o",
                                     model.string()};
    args.insert(args.end(), options.begin(), options.end());
    return run_cli(args);
  }
  // The 'test' clips' .align files, each holding the next test clip's sentence.
  fs::path wrong_transcripts() {
    const std::vector<std::string> ids = testing::sample_ids();
    fs::create_directories(temp("wrong"));
    for (std::size_t i = 20; i < ids.size(); ++i)
      fs::copy_file(sample_align(ids[i + 1 < ids.size() ? i + 1 : 20]), temp("wrong") / (ids[i] + ".align"),
                    fs::copy_options::overwrite_existing);
    return temp("wrong");
  }
  // `aligner evaluate` on the 'test' clips with `transcripts`, the model's own refusal checks on.
  testing::CliResult evaluate_checked(const fs::path& model, const fs::path& transcripts) {
    return run_cli({"aligner", "evaluate", (sample_dir() / "video").string(), "--transcripts", transcripts.string(),
                    "--split", temp("split.tsv").string(), "--role", "test", "--aligner", model.string(),
                    "--no-recognition", "--report", temp("report.json").string()});
  }
  static std::string bytes(const fs::path& p) {
    std::ifstream f(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(f), {});
  }
};

TEST_F(AlignTraining, TrainsOnEmbeddedClipsAndAlignsWithTheResult) {
  // So little data gives a rough model; the check is that training, saving and aligning work end
  // to end.
  const fs::path model = temp("small.hmm");
  const auto trained = train(model, {});
  ASSERT_EQ(trained.exit_code, 0) << trained.err;
  const auto evaluated = evaluate(model);
  ASSERT_EQ(evaluated.exit_code, 0) << evaluated.err;
  EXPECT_NE(evaluated.out.find("clips aligned        10/10"), std::string::npos) << evaluated.out;
  EXPECT_NE(evaluated.out.find("first word start"), std::string::npos) << evaluated.out;
  const nlohmann::json report = nlohmann::json::parse(std::ifstream(temp("report.json")));
  EXPECT_GE(report["within_40ms"].get<double>(), 0.5) << evaluated.out;
  EXPECT_LT(report["phone_error_rate"].get<double>(), 1.0) << evaluated.out;
  // Training twice gives the same file, byte for byte.
  const auto again = train(temp("again.hmm"), {"--threads", "1"});
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_EQ(bytes(model), bytes(temp("again.hmm")));
  // The .align transcripts have word times, so the model learnt boundary corrections (10 bytes a
  // phone pair); without them the file is the same model less that section.
  const auto plain = run_cli({"aligner", "train", (sample_dir() / "video").string(), "--transcripts",
                              (sample_dir() / "align").string(), "--split", temp("split.tsv").string(), "--role",
                              "train", "--mixtures", "1", "--flat-iterations", "4", "--no-boundary-corrections", "-o",
                              temp("plain.hmm").string()});
  ASSERT_EQ(plain.exit_code, 0) << plain.err;
  EXPECT_GT(bytes(model).size(), bytes(temp("plain.hmm")).size() + 10 * 20);
}

TEST_F(AlignTraining, LearnsWithinTheReferenceTimesWhenTheTranscriptsHaveThem) {
  // .align transcripts have word times: by default each word is confined to them in training,
  // and word HMMs are trained; far more boundaries fall within 40 ms on the ten held-out clips
  // than trained freely (docs/PERFORMANCE.md, "Aligner", "In the test suite").
  const auto confined = train(temp("confined.hmm"), {}, true);
  ASSERT_EQ(confined.exit_code, 0) << confined.err;
  EXPECT_NE(confined.err.find("training on 20 utterances, within their reference times, with word HMMs"),
            std::string::npos)
      << confined.err;
  ASSERT_EQ(evaluate(temp("confined.hmm")).exit_code, 0);
  const double confined_40ms = nlohmann::json::parse(std::ifstream(temp("report.json")))["within_40ms"].get<double>();
  const auto free = train(temp("free.hmm"), {"--no-reference-times"}, true);
  ASSERT_EQ(free.exit_code, 0) << free.err;
  EXPECT_NE(free.err.find("training on 20 utterances\n"), std::string::npos) << free.err;
  ASSERT_EQ(evaluate(temp("free.hmm")).exit_code, 0);
  const double free_40ms = nlohmann::json::parse(std::ifstream(temp("report.json")))["within_40ms"].get<double>();
  EXPECT_GE(confined_40ms, 0.85);
  EXPECT_GT(confined_40ms, free_40ms + 0.15);

  // Plain-text transcripts have no times: trained freely by default, an error when asked for.
  EXPECT_TRUE(testing::is_one_error_line(train_on_plain_text(temp("txt.hmm"), {"--reference-times"}),
                                         "reference times need word times", 1));
  EXPECT_FALSE(fs::exists(temp("txt.hmm")));
  const auto untimed = train_on_plain_text(temp("txt.hmm"), {"--verbose"});
  ASSERT_EQ(untimed.exit_code, 0) << untimed.err;
  EXPECT_EQ(untimed.err.find("within their reference times"), std::string::npos) << untimed.err;

  EXPECT_EQ(train(temp("bad.hmm"), {"--reference-tolerance", "-1"}).exit_code, 2);
  EXPECT_EQ(train(temp("bad.hmm"), {"--reference-times", "--no-reference-times"}).exit_code, 2);
  EXPECT_FALSE(fs::exists(temp("bad.hmm")));
}

TEST_F(AlignTraining, PlainTextVoicesBorrowTheCorrectionsOfAFreelyTrainedModel) {
  const fs::path donor = testing::shipped_model_file("aligner_free.hmm");
  ASSERT_EQ(train_on_plain_text(temp("own.hmm"), {}).exit_code, 0);
  // With the donor's recipe (its features, no pauses between words) nothing is said but what was done.
  const std::vector<std::string> recipe = {"--config", temp("grid.cfg").string(), "--no-short-pause",
                                           "--no-inter-word-silence"};
  std::ofstream(temp("grid.cfg")) << "TARGETKIND = MFCC_E_D_A_Z\n";
  std::vector<std::string> options = recipe;
  options.insert(options.end(), {"--boundary-corrections-from", donor.string()});
  const auto borrowed = train_on_plain_text(temp("borrowed.hmm"), options);
  ASSERT_EQ(borrowed.exit_code, 0) << borrowed.err;
  EXPECT_EQ(borrowed.err, "") << borrowed.err;
  ASSERT_EQ(train_on_plain_text(temp("plain.hmm"), recipe).exit_code, 0);
  // The donor's 184 phone pairs, 10 bytes each, are the difference between the two files.
  EXPECT_GT(bytes(temp("borrowed.hmm")).size(), bytes(temp("plain.hmm")).size() + 10 * 150);
  // Aligned with them, the boundaries move, by whole frames and at most the largest correction
  // (BoundaryCorrectionOptions::max_shift, 100 ms).
  const auto align_with = [&](const fs::path& model, const fs::path& out) {
    return run_cli({"align", sample_video("bbie9s").string(), "--transcript", sample_align("bbie9s").string(),
                    "--aligner", model.string(), "--mismatch-threshold", "20", "-o", out.string()});
  };
  ASSERT_EQ(align_with(temp("borrowed.hmm"), temp("b.json")).exit_code, 0);
  ASSERT_EQ(align_with(temp("plain.hmm"), temp("p.json")).exit_code, 0);
  const nlohmann::json b = nlohmann::json::parse(std::ifstream(temp("b.json")));
  const nlohmann::json p = nlohmann::json::parse(std::ifstream(temp("p.json")));
  int moved = 0;
  for (std::size_t w = 0; w < p["words"].size(); ++w)
    for (const char* edge : {"start", "end"}) {
      const double shift = b["words"][w][edge].get<double>() - p["words"][w][edge].get<double>();
      EXPECT_LE(std::abs(shift), 0.100 + 1e-9);
      EXPECT_NEAR(shift * 100, std::round(shift * 100), 1e-6);
      moved += std::abs(shift) > 1e-9;
    }
  EXPECT_GE(moved, 3);

  // Trained otherwise than the donor: warned. Transcripts with times learn their own: a usage
  // error. A donor without corrections, or no file: errors.
  const auto other = train_on_plain_text(temp("other.hmm"), {"--boundary-corrections-from", donor.string()});
  ASSERT_EQ(other.exit_code, 0) << other.err;
  EXPECT_NE(other.err.find("its boundary corrections were learnt with other features: they may not fit"),
            std::string::npos)
      << other.err;
  const auto timed = train(temp("timed.hmm"), {"--boundary-corrections-from", donor.string()});
  EXPECT_EQ(timed.exit_code, 2) << timed.err;
  EXPECT_NE(timed.err.find("is for transcripts without word times"), std::string::npos) << timed.err;
  EXPECT_FALSE(fs::exists(temp("timed.hmm")));
  EXPECT_TRUE(testing::is_one_error_line(
      train_on_plain_text(temp("x.hmm"), {"--boundary-corrections-from", temp("own.hmm").string()}),
      "has no boundary corrections", 1));
  EXPECT_EQ(train_on_plain_text(temp("x.hmm"), {"--boundary-corrections-from", temp("missing.hmm").string()}).exit_code,
            2);
  EXPECT_FALSE(fs::exists(temp("x.hmm")));
}

TEST_F(AlignTraining, WordHmmsTrainDeterministicallyAndAlign) {
  const std::vector<std::string> words = {"--word-hmms", "--word-hmm-min-count", "3", "--word-hmm-iterations", "2"};
  const fs::path model = temp("words.hmm");
  const auto trained = train(model, words, true);
  ASSERT_EQ(trained.exit_code, 0) << trained.err;
  EXPECT_NE(trained.err.find(" word HMMs, for the pronunciations used at least 3 times"), std::string::npos)
      << trained.err;
  EXPECT_EQ(trained.err.find("lipmotion: 0 word HMMs"), std::string::npos) << trained.err;
  std::vector<std::string> one_thread = words;
  one_thread.insert(one_thread.end(), {"--threads", "1"});
  ASSERT_EQ(train(temp("again.hmm"), one_thread).exit_code, 0);
  EXPECT_EQ(bytes(model), bytes(temp("again.hmm")));
  const auto evaluated = evaluate(model);
  ASSERT_EQ(evaluated.exit_code, 0) << evaluated.err;
  EXPECT_NE(evaluated.out.find("clips aligned        10/10"), std::string::npos) << evaluated.out;
  const nlohmann::json report = nlohmann::json::parse(std::ifstream(temp("report.json")));
  // Trained within the .align times; trained freely (--no-reference-times) so rough a model falls
  // far below (docs/PERFORMANCE.md, "Aligner", "In the test suite").
  EXPECT_GE(report["within_40ms"].get<double>(), 0.85) << evaluated.out;
  // A word outside GRID ("into", from CMUdict) aligns through the phone HMMs, the others through
  // the word HMMs of their pronunciations.
  const auto aligned =
      run_cli({"align", sample_video("bbie9s").string(), "--text", "bin blue into e nine soon", "--aligner",
               model.string(), "--mismatch-threshold", "20", "-o", temp("a.json").string()});
  EXPECT_EQ(aligned.exit_code, 0) << aligned.err;
  const auto bad = train(temp("bad.hmm"), {"--word-hmms", "--word-hmm-states", "0"});
  EXPECT_EQ(bad.exit_code, 2) << bad.err;
  EXPECT_FALSE(fs::exists(temp("bad.hmm")));
}

TEST_F(AlignTraining, TwentyClipsAcceptTheirVoicesNewSentences) {
  // Trained from a flat start on the 20 clips' words, the refusal statistics measured on held-out
  // folds. (So rough a model cannot tell wrong sentences of the same grammar from right ones; adapted
  // from another voice's model it can: AdaptsAnotherVoicesModelToPlainTextClips.)
  ASSERT_EQ(run_cli({"aligner", "train", (sample_dir() / "video").string(), "--transcripts",
                     (sample_dir() / "align").string(), "--split", temp("split.tsv").string(), "--role", "train",
                     "--no-reference-times", "-o", temp("twenty.hmm").string()})
                .exit_code,
            0);
  const auto right = evaluate_checked(temp("twenty.hmm"), sample_dir() / "align");
  ASSERT_EQ(right.exit_code, 0) << right.err;
  EXPECT_NE(right.out.find("clips aligned        10/10"), std::string::npos) << right.out;
  // Judged by the training clips' own figures, as before, the new sentences are refused too.
  ASSERT_EQ(run_cli({"aligner", "train", (sample_dir() / "video").string(), "--transcripts",
                     (sample_dir() / "align").string(), "--split", temp("split.tsv").string(), "--role", "train",
                     "--no-reference-times", "--held-out-folds", "0", "-o", temp("own.hmm").string()})
                .exit_code,
            0);
  const auto own = evaluate_checked(temp("own.hmm"), sample_dir() / "align");
  if (own.exit_code == 0) {
    EXPECT_LE(nlohmann::json::parse(std::ifstream(temp("report.json")))["aligned"].get<int>(), 5) << own.out;
  }
}

TEST_F(AlignTraining, AdaptsAnotherVoicesModelToPlainTextClips) {
  const fs::path prior = testing::shipped_model_file("aligner_free.hmm");
  const auto adapted = train_on_plain_text(temp("adapted.hmm"), {"--adapt-from", prior.string(), "--verbose"});
  ASSERT_EQ(adapted.exit_code, 0) << adapted.err;
  EXPECT_NE(adapted.err.find("training on 20 utterances, adapted from "), std::string::npos) << adapted.err;
  EXPECT_NE(adapted.err.find("word pairs from " + prior.string()), std::string::npos)
      << adapted.err;  // its corrections
  ASSERT_EQ(train_on_plain_text(temp("again.hmm"), {"--adapt-from", prior.string(), "--threads", "1"}).exit_code, 0);
  EXPECT_EQ(bytes(temp("adapted.hmm")), bytes(temp("again.hmm")));
  const auto right = evaluate_checked(temp("adapted.hmm"), sample_dir() / "align");
  ASSERT_EQ(right.exit_code, 0) << right.err;
  EXPECT_NE(right.out.find("clips aligned        10/10"), std::string::npos) << right.out;
  const nlohmann::json right_report = nlohmann::json::parse(std::ifstream(temp("report.json")));
  const double adapted_20ms = right_report["within_20ms"].get<double>();
  // The report says what the checks refuse above, beside the largest figures they accepted.
  EXPECT_NE(right.out.find("largest local mismatch"), std::string::npos) << right.out;
  const double local_threshold = right_report["refused_above"]["local_mismatch"].get<double>();
  EXPECT_GE(local_threshold, 8.0);
  EXPECT_GE(right_report["refused_above"]["mismatch"].get<double>(), 1.0);
  for (const nlohmann::json& clip : right_report["per_clip"])
    EXPECT_LE(clip["local_mismatch"].get<double>(), local_threshold) << clip["id"];
  // Wrong sentences are refused, all or all but one or two (those sharing half their words with the
  // right one).
  const auto wrong = evaluate_checked(temp("adapted.hmm"), wrong_transcripts());
  if (wrong.exit_code == 0) {
    EXPECT_LE(nlohmann::json::parse(std::ifstream(temp("report.json")))["aligned"].get<int>(), 2) << wrong.err;
  } else {
    EXPECT_TRUE(testing::is_one_error_line(wrong, "aligned none of the 10 clips", 1));
  }
  // From a flat start the same 20 clips teach far less.
  ASSERT_EQ(train_on_plain_text(temp("flat.hmm"), {}).exit_code, 0);
  ASSERT_EQ(evaluate(temp("flat.hmm")).exit_code, 0);
  const double flat_20ms = nlohmann::json::parse(std::ifstream(temp("report.json")))["within_20ms"].get<double>();
  EXPECT_GE(adapted_20ms, 0.85);
  EXPECT_GT(adapted_20ms, flat_20ms + 0.1);

  // The prior's features are the model's: another configuration is a usage error.
  std::ofstream(temp("grid.cfg")) << "TARGETKIND = MFCC_E_D_A_Z\n";
  const auto configured =
      train_on_plain_text(temp("x.hmm"), {"--adapt-from", prior.string(), "--config", temp("grid.cfg").string()});
  EXPECT_TRUE(testing::is_one_error_line(configured, "keeps the prior model's features", 2));
  EXPECT_EQ(train_on_plain_text(temp("x.hmm"), {"--adapt-from", temp("missing.hmm").string()}).exit_code, 2);
  EXPECT_EQ(train_on_plain_text(temp("x.hmm"), {"--adapt-from", prior.string(), "--map-prior-weight", "0"}).exit_code,
            2);
  for (const std::vector<std::string>& absurd :
       {std::vector<std::string>{"--mllr-iterations", "-1"}, {"--mllr-iterations", "101"}, {"--mllr-blocks", "0"}}) {
    std::vector<std::string> options = {"--adapt-from", prior.string()};
    options.insert(options.end(), absurd.begin(), absurd.end());
    EXPECT_EQ(train_on_plain_text(temp("x.hmm"), options).exit_code, 2) << absurd.front() << " " << absurd.back();
  }
  EXPECT_TRUE(testing::is_one_error_line(
      train_on_plain_text(temp("x.hmm"), {"--adapt-from", prior.string(), "--mllr-blocks", "2"}),
      "MLLR blocks (2) must divide the feature dimension (39)", 2));
  EXPECT_FALSE(fs::exists(temp("x.hmm")));
}

}  // namespace
}  // namespace lipmotion
