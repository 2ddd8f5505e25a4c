// lipmotion speaker build on embedded clips with plain-text transcripts, as a new user brings
// them: the speaker folder (manifest, models, report card), used by animate from another working
// folder, a killed build resumed to the same speaker, and the model resolver's refusals.
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "support/test_support.hpp"

namespace lipmotion::testing {
namespace {
namespace fs = std::filesystem;
using Json = nlohmann::json;

// The words of a GRID .align file, as a user's plain ID.txt would hold them.
std::string words_of(const fs::path& align) {
  std::ifstream in(align);
  std::string start, end, word, words;
  while (in >> start >> end >> word)
    if (word != "sil" && word != "sp") words += (words.empty() ? "" : " ") + word;
  return words + "\n";
}

// `count` embedded clips, each ID.mpg beside ID.txt.
fs::path make_recordings(const fs::path& dir, std::size_t count) {
  fs::create_directories(dir);
  const std::vector<std::string> ids = sample_ids();
  for (std::size_t i = 0; i < count && i < ids.size(); ++i) {
    fs::copy_file(sample_video(ids[i]), dir / (ids[i] + ".mpg"));
    write_file(dir / (ids[i] + ".txt"), words_of(sample_align(ids[i])));
  }
  return dir;
}

// One long recording of the embedded clips `ids` one after another (each 3 s), with its SubRip
// subtitles, one cue per clip: what a user with a talk and its captions brings.
void make_long_recording(const fs::path& dir, const std::vector<std::string>& ids) {
  std::vector<std::string> ffmpeg{"/usr/bin/ffmpeg", "-nostdin", "-loglevel", "error", "-y"};
  std::string streams;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    ffmpeg.insert(ffmpeg.end(), {"-i", sample_video(ids[i]).string()});
    streams += fmt::format("[{0}:v][{0}:a]", i);
  }
  ffmpeg.insert(ffmpeg.end(), {"-filter_complex", streams + fmt::format("concat=n={}:v=1:a=1[v][a]", ids.size()),
                               "-map", "[v]", "-map", "[a]", "-c:v", "libx264", "-preset", "veryfast", "-crf", "18",
                               "-c:a", "aac", (dir / "talk.mp4").string()});
  const CliResult made = run_program(ffmpeg);
  ASSERT_EQ(made.exit_code, 0) << made.err;
  std::string srt;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    const std::string words = words_of(sample_align(ids[i]));
    srt += fmt::format("{}\n00:00:{:02d},020 --> 00:00:{:02d},980\n{}\n", i + 1, 3 * i, 3 * i + 2, words);
  }
  write_file(dir / "talk.srt", srt);
}

Json read_json(const fs::path& file) { return Json::parse(file_contents(file)); }

std::vector<Json> json_lines(const std::string& text) {
  std::vector<Json> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);)
    if (!line.empty() && line.front() == '{') lines.push_back(Json::parse(line));
  return lines;
}

class SpeakerBuildTest : public TempDirTest {};

TEST_F(SpeakerBuildTest, BuildsASpeakerThatAnimatesFromAnyFolder) {
  const fs::path recordings = make_recordings(temp("recordings"), 12);
  write_file(recordings / "stray.mp4", "not a video");  // a clip that cannot be used, and no transcript
  const std::vector<std::string> ids = sample_ids();
  make_long_recording(recordings, {ids[12], ids[13], ids[14]});  // cut into talk_001 … talk_003
  const fs::path speaker = fs::absolute(temp("me"));
  const CliResult built = run_cli({"speaker", "build", recordings.string(), "-o", speaker.string(), "--held-out", "2",
                                   "--annotate-frames", "120", "--progress=json"});
  ASSERT_EQ(built.exit_code, 0) << built.err;
  EXPECT_NE(built.out.find("15 of 16 clips used"), std::string::npos) << built.out;
  EXPECT_EQ(built.err.find("talk.mp4: no transcript"), std::string::npos) << "its subtitles are its transcript";

  // Progress for programs: JSON lines naming the stages, each ending at its total.
  std::set<std::string> stages;
  for (const Json& line : json_lines(built.err)) {
    ASSERT_TRUE(line.contains("stage") && line.contains("done") && line.contains("total") && line.contains("seconds"));
    stages.insert(line["stage"].get<std::string>());
  }
  for (const char* stage : {"reading clips", "tracking"})
    EXPECT_TRUE(stages.count(stage)) << stage << " in " << built.err;

  // The manifest names the models with their checksums; the resolver reads it.
  const Json manifest = read_json(speaker / "speaker.json");
  EXPECT_EQ(manifest["format"], "lipmotion-speaker");
  EXPECT_EQ(manifest["version"], 1);
  EXPECT_EQ(manifest["models"]["default_dynamics"], "dpds");
  EXPECT_EQ(manifest["models"]["mouth_calibration"], "face.mouth.json");
  EXPECT_EQ(manifest["models"]["head_motion"], "head_motion.json");
  EXPECT_EQ(manifest["models"]["blinks"], "blinks.json");
  for (const char* file :
       {"aligner.hmm", "face.aam", "dpds.json", "face.mouth.json", "head_motion.json", "blinks.json"}) {
    ASSERT_TRUE(fs::exists(speaker / file)) << file;
    EXPECT_TRUE(fs::file_size(speaker / file) > 0) << file;
    EXPECT_EQ(manifest["checksums"][file].get<std::string>().size(), 64u) << file;
  }
  ASSERT_EQ(manifest["clips"].size(), 16u);
  std::size_t held_out = 0, used = 0;
  for (const Json& clip : manifest["clips"]) {
    held_out += clip["role"] == "held-out" ? 1 : 0;
    used += clip["used"].get<bool>() ? 1 : 0;
    if (clip["id"].get<std::string>().rfind("talk_", 0) == 0) {
      EXPECT_TRUE(clip["transcript"].get<std::string>().ends_with(".txt"));
    }
    if (clip["id"] == "stray") {
      EXPECT_FALSE(clip["used"].get<bool>());
      EXPECT_NE(clip["problem"].get<std::string>().find("no transcript"), std::string::npos);
    }
  }
  EXPECT_EQ(held_out, 2u);
  EXPECT_EQ(used, 15u);

  // The report card: every clip, the held-out figures, a figure and the preview.
  const Json report = read_json(speaker / "report" / "report.json");
  ASSERT_EQ(report["held_out"].size(), 1u);
  const Json& dpds = report["held_out"][0];
  EXPECT_EQ(dpds["clips"], 2);
  EXPECT_GT(dpds["relative_l1"].get<double>(), 0.1);
  EXPECT_LT(dpds["relative_l1"].get<double>(), 2.0);
  EXPECT_GT(dpds["velocity_ratio"].get<double>(), 0.2);
  const std::string clips_csv = file_contents(speaker / "report" / "clips.csv");
  EXPECT_EQ(std::count(clips_csv.begin(), clips_csv.end(), '\n'), 17);
  EXPECT_NE(file_contents(speaker / "report" / "report.md").find("relative L1"), std::string::npos);
  EXPECT_NE(file_contents(speaker / "report" / "report.md").find("| transcript fit |"), std::string::npos);
  // Every aligned clip says how near its transcript came to being refused (0: free recognition
  // found nothing better than its words).
  double largest_fit = 0.0;
  for (const Json& clip : report["clips"])
    if (clip["aligned"].get<bool>()) {
      EXPECT_LE(clip["transcript_fit"].get<double>(), 1.0) << clip["id"];
      largest_fit = std::max(largest_fit, clip["transcript_fit"].get<double>());
    }
  EXPECT_GT(largest_fit, 0.0);
  EXPECT_GT(fs::file_size(speaker / "report" / "preview.mp4"), 10000u);

  // The blinks, learnt from the training clips' eyes: in blinks.json, the report and each
  // training clip's row.
  const Json& blinks = report["blinks"];
  ASSERT_TRUE(blinks["learnt"].get<bool>()) << blinks.dump();
  EXPECT_EQ(blinks["clips"], 13) << "every training clip shows the eyes";
  EXPECT_TRUE(blinks["without_eyes"].empty()) << blinks.dump();
  EXPECT_GE(blinks["blinks"].get<int>(), 5);
  EXPECT_GT(blinks["rate_per_minute"].get<double>(), 2);
  EXPECT_LT(blinks["rate_per_minute"].get<double>(), 60);
  EXPECT_GT(blinks["duration_seconds"]["mean"].get<double>(), 0.04);
  EXPECT_LT(blinks["duration_seconds"]["mean"].get<double>(), 0.5);
  const Json learnt = read_json(speaker / "blinks.json");
  EXPECT_EQ(learnt["format"], "lipmotion-blinks");
  EXPECT_EQ(learnt["blinks"], blinks["blinks"]);
  std::size_t counted = 0;
  for (const Json& clip : report["clips"]) {
    EXPECT_EQ(clip.contains("blinks"), clip["role"] == "train" && clip["id"] != "stray") << clip.dump();
    counted += clip.value("blinks", 0u);
  }
  EXPECT_EQ(counted, blinks["blinks"].get<std::size_t>());
  EXPECT_NE(file_contents(speaker / "report" / "report.md").find("## Blinks"), std::string::npos);
  EXPECT_NE(built.out.find(" a minute"), std::string::npos) << built.out;

  // From another working folder: by --speaker, and by LIPMOTION_SPEAKER.
  const fs::path elsewhere = temp("elsewhere");
  fs::create_directories(elsewhere);
  CliOptions in_elsewhere;
  in_elsewhere.working_dir = elsewhere;
  const CliResult by_option = run_cli({"animate", "--speaker", speaker.string(), "--text", "bin blue at f two now",
                                       "-o", "a.mp4", "--track-out", "a.track.csv", "--blendshapes", "a.blend.csv"},
                                      {}, in_elsewhere);
  ASSERT_EQ(by_option.exit_code, 0) << by_option.err;
  EXPECT_GT(fs::file_size(elsewhere / "a.mp4"), 1000u);
  EXPECT_NE(file_contents(elsewhere / "a.blend.csv").find("JawOpen"), std::string::npos)
      << "the speaker's own calibration";
  EXPECT_NE(file_contents(elsewhere / "a.track.csv").find("# face_model_id=fnv1a64:"), std::string::npos);
  CliOptions by_env = in_elsewhere;
  by_env.env = {{"LIPMOTION_SPEAKER", speaker.string()}};
  const CliResult by_variable = run_cli(
      {"align", (recordings / "bbie9s.mpg").string(), "--text", "bin blue in e nine soon", "-o", "b.json"}, {}, by_env);
  ASSERT_EQ(by_variable.exit_code, 0) << by_variable.err;
  EXPECT_TRUE(fs::exists(elsewhere / "b.json"));
  const CliResult kind_name = run_cli({"generate", "--speaker", speaker.string(), "--model", "dpds", "--alignment",
                                       "b.json", "--fps", "25", "-o", "b.track.csv"},
                                      {}, in_elsewhere);
  ASSERT_EQ(kind_name.exit_code, 0) << kind_name.err;

  // A face model and a dynamics model that were not trained together are refused.
  EXPECT_TRUE(is_one_error_line(run_cli({"animate", "--speaker", speaker.string(), "--aam",
                                         shipped_model_file("face.aam").string(), "--text", "bin blue", "-o", "c.mp4"},
                                        {}, in_elsewhere),
                                "another face model", 1));
  EXPECT_TRUE(is_one_error_line(
      run_cli({"aam", "render", "b.track.csv", "--aam", shipped_model_file("face.aam").string(), "-o", "c.mp4"}, {},
              in_elsewhere),
      "another face model", 1));
  EXPECT_TRUE(is_one_error_line(run_cli({"generate", "--speaker", speaker.string(), "--model", "slds", "--alignment",
                                         "b.json", "--fps", "25", "-o", "c.track.csv"},
                                        {}, in_elsewhere),
                                "has no dynamics model", 1));
  EXPECT_TRUE(is_one_error_line(run_cli({"animate", "--speaker", elsewhere.string(), "--text", "bin", "-o", "c.mp4"}),
                                "not a speaker folder", 1));

  // Run again: everything is reused.
  const CliResult again = run_cli({"-v", "speaker", "build", recordings.string(), "-o", speaker.string(), "--held-out",
                                   "2", "--annotate-frames", "120", "--no-preview"});
  ASSERT_EQ(again.exit_code, 0) << again.err;
  for (const char* pass : {"aligner reused", "align reused", "face reused", "track reused", "dynamics reused",
                           "face extras reused", "blinks reused"})
    EXPECT_NE(again.err.find(pass), std::string::npos) << pass << " in " << again.err;

  // A dynamics model trained by another version of the fitting (so its key says) is trained again.
  const fs::path dynamics_key = speaker / "work" / "dpds.json.key";
  nlohmann::json key = read_json(dynamics_key);
  ASSERT_TRUE(key.contains("fit") && key["fit"].contains("motion_filter")) << key.dump();
  ASSERT_TRUE(key.contains("training_algorithm")) << key.dump();
  key["training_algorithm"] = key["training_algorithm"].get<int>() - 1;
  write_file(dynamics_key, key.dump());
  const CliResult retrained = run_cli({"-v", "speaker", "build", recordings.string(), "-o", speaker.string(),
                                       "--held-out", "2", "--annotate-frames", "120", "--no-preview"});
  ASSERT_EQ(retrained.exit_code, 0) << retrained.err;
  EXPECT_EQ(retrained.err.find("dynamics reused"), std::string::npos) << retrained.err;
  EXPECT_NE(retrained.err.find("face reused"), std::string::npos) << retrained.err;

  // A clip added: the joint models are made again, but each old clip's reading (checksums,
  // duration), its annotation landmarks and its eyes are reused, untouched; the new clip gets its own.
  const fs::path work = speaker / "work";
  const std::string old_clip = ids[0];
  std::map<fs::path, fs::file_time_type> kept;
  for (const fs::path& file : {work / "clips" / (old_clip + ".json"), work / "landmarks" / (old_clip + ".landmarks"),
                               work / "eyes" / (old_clip + ".eyes.json")})
    for (const fs::path& cached : {file, fs::path(file.string() + ".key")}) {
      ASSERT_TRUE(fs::exists(cached)) << cached;
      kept[cached] = fs::last_write_time(cached);
    }
  const std::string annotate_key = file_contents(work / "annotations" / "sample.done.key");
  fs::copy_file(sample_video(ids[15]), recordings / (ids[15] + ".mpg"));
  write_file(recordings / (ids[15] + ".txt"), words_of(sample_align(ids[15])));
  const CliResult added = run_cli({"-v", "speaker", "build", recordings.string(), "-o", speaker.string(), "--held-out",
                                   "2", "--annotate-frames", "120", "--no-preview"});
  ASSERT_EQ(added.exit_code, 0) << added.err;
  EXPECT_NE(added.err.find("aligner done"), std::string::npos) << added.err;
  EXPECT_NE(file_contents(work / "annotations" / "sample.done.key"), annotate_key)
      << "the sample includes the new clip";
  for (const auto& [cached, time] : kept) EXPECT_EQ(fs::last_write_time(cached), time) << cached << " was redone";
  EXPECT_TRUE(fs::exists(work / "clips" / (ids[15] + ".json.key")));
  const Json added_report = read_json(speaker / "report" / "report.json");
  EXPECT_EQ(added_report["blinks"]["clips"], 14);
  for (const Json& clip : added_report["clips"])
    if (clip["role"] == "train" && clip["id"] != "stray") {
      EXPECT_TRUE(fs::exists(work / "eyes" / (clip["id"].get<std::string>() + ".eyes.json.key"))) << clip["id"];
    }
  EXPECT_EQ(read_json(speaker / "speaker.json")["clips"].size(), 17u);
}

TEST_F(SpeakerBuildTest, APlanRunByGnuParallelAndAKilledBuildResumedMakeTheSameSpeaker) {
  const fs::path recordings = fs::absolute(make_recordings(temp("recordings"), 8));
  const std::vector<std::string> options{"--held-out", "1", "--annotate-frames", "60", "--no-preview"};
  auto with_options = [&](std::vector<std::string> call) {
    call.insert(call.end(), options.begin(), options.end());
    return call;
  };
  // One way: the plan, its per-clip jobs run by GNU parallel, and the build from the plan.
  const fs::path jobs = temp("jobs"), planned = temp("a") / "me";
  const CliResult plan = run_cli(with_options({"speaker", "plan", recordings.string(), "-o", jobs.string()}));
  ASSERT_EQ(plan.exit_code, 0) << plan.err;
  const std::string lines = file_contents(jobs / "jobs.txt");
  ASSERT_EQ(std::count(lines.begin(), lines.end(), '\n'), 8) << lines;
  EXPECT_NE(lines.find(" speaker clip "), std::string::npos);
  CliOptions with_this_build;
  with_this_build.env = {{"LIPMOTION", lipmotion_binary().string()}};
  const CliResult parallel =
      run_program({(source_dir() / "scripts" / "speaker_parallel").string(), jobs.string(), planned.string(), "2"}, {},
                  with_this_build);
  ASSERT_EQ(parallel.exit_code, 0) << parallel.err;
  std::size_t observed = 0;
  for (const auto& entry : fs::directory_iterator(jobs / "work" / "eyes"))
    observed += entry.path().string().ends_with(".eyes.json.key") ? 1 : 0;
  EXPECT_EQ(observed, 7u) << "each training clip's job read its eyes";
  // The other: a build killed part-way (after the joint passes, during the per-clip work), run
  // again and killed while reading the clips' eyes, then run to the end.
  const fs::path resumed = temp("b") / "me";
  const std::vector<std::string> build =
      with_options({"speaker", "build", recordings.string(), "-o", resumed.string()});
  std::vector<std::string> progress = build;
  progress.push_back("--progress=json");
  CliOptions kill_while_tracking;
  kill_while_tracking.kill_when_err_has = R"({"stage":"tracking","done":1,)";
  const CliResult killed = run_cli(progress, {}, kill_while_tracking);
  ASSERT_NE(killed.exit_code, 0) << "the build finished before it was killed: kill it earlier";
  EXPECT_FALSE(fs::exists(resumed / "speaker.json"));
  CliOptions kill_while_finding_blinks;
  kill_while_finding_blinks.kill_when_err_has = R"({"stage":"finding blinks","done":1,)";
  const CliResult killed_again = run_cli(progress, {}, kill_while_finding_blinks);
  ASSERT_NE(killed_again.exit_code, 0) << "the build finished before it was killed: kill it earlier";
  EXPECT_FALSE(fs::exists(resumed / "speaker.json"));
  const CliResult rest = run_cli(build);
  ASSERT_EQ(rest.exit_code, 0) << rest.err;
  for (const char* file : {"speaker.json", "aligner.hmm", "face.aam", "dpds.json", "blinks.json", "report/report.json",
                           "report/clips.csv"})
    EXPECT_EQ(file_contents(planned / file), file_contents(resumed / file)) << file;
}

// The embedded speaker blinks often (nearly every clip shows one), so any speaker of a few of his
// clips learns blinks; a speaker of the three clips in which he blinks once in all does not. A
// clip without a face (a test pattern with a tone) shows no eyes.
TEST_F(SpeakerBuildTest, ASpeakerWhoseClipsShowTooFewBlinksHasNoneAndSaysWhy) {
  const fs::path recordings = temp("recordings");
  fs::create_directories(recordings);
  for (const char* id : {"bgig7s", "sria7s", "pbiizn"}) {
    fs::copy_file(sample_video(id), recordings / (std::string(id) + ".mpg"));
    write_file(recordings / (std::string(id) + ".txt"), words_of(sample_align(id)));
  }
  const CliResult pattern =
      run_program({"/usr/bin/ffmpeg", "-nostdin", "-loglevel", "error", "-y", "-f", "lavfi", "-i",
                   "testsrc=size=360x288:rate=25:duration=3", "-f", "lavfi", "-i", "sine=frequency=220:duration=3",
                   "-c:v", "mpeg2video", "-c:a", "mp2", (recordings / "noface.mpg").string()});
  ASSERT_EQ(pattern.exit_code, 0) << pattern.err;
  write_file(recordings / "noface.txt", "bin blue at f two now\n");
  const fs::path speaker = fs::absolute(temp("me"));
  const std::vector<std::string> build{
      "-v", "speaker", "build", recordings.string(), "-o", speaker.string(), "--annotate-frames", "60", "--no-preview"};
  const CliResult built = run_cli(build);
  ASSERT_EQ(built.exit_code, 0) << built.err;
  EXPECT_NE(built.out.find("no blinks (see report/)"), std::string::npos) << built.out;
  EXPECT_FALSE(fs::exists(speaker / "blinks.json"));
  EXPECT_FALSE(read_json(speaker / "speaker.json")["models"].contains("blinks"));
  const auto says_why = [&] {
    const Json blinks = read_json(speaker / "report" / "report.json")["blinks"];
    EXPECT_FALSE(blinks["learnt"].get<bool>());
    EXPECT_EQ(blinks["blinks"], 1);
    EXPECT_EQ(blinks["clips"], 3);
    EXPECT_EQ(blinks["frames"], 225);
    EXPECT_NE(blinks["problem"].get<std::string>().find("at least 5 blinks"), std::string::npos) << blinks.dump();
    ASSERT_EQ(blinks["without_eyes"].size(), 1u);
    EXPECT_EQ(blinks["without_eyes"][0], "noface: no face found in any frame");
    EXPECT_NE(file_contents(speaker / "report" / "report.md").find("No blinks.json: blinks need at least 5 blinks"),
              std::string::npos);
  };
  says_why();

  // Run again: the reason is kept with the rest, and animate keeps the eyes open.
  const CliResult again = run_cli(build);
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_NE(again.err.find("blinks reused"), std::string::npos) << again.err;
  says_why();
  const CliResult animated =
      run_cli({"-v", "animate", "--speaker", speaker.string(), "--text", "bin blue", "-o", temp("a.mp4").string()});
  ASSERT_EQ(animated.exit_code, 0) << animated.err;
  EXPECT_NE(animated.err.find("the eyes stay open"), std::string::npos) << animated.err;
}

TEST_F(SpeakerBuildTest, BadCallsAreOneLineErrors) {
  EXPECT_TRUE(is_one_error_line(run_cli({"speaker", "build", temp("none").string(), "-o", temp("me").string()}),
                                "not a file or folder", 1));
  const fs::path recordings = make_recordings(temp("recordings"), 2);
  EXPECT_TRUE(is_one_error_line(
      run_cli({"speaker", "build", recordings.string(), "-o", temp("me").string(), "--models", "dpds,nope"}), "nope",
      2));
  EXPECT_TRUE(is_one_error_line(
      run_cli({"speaker", "build", recordings.string(), "-o", temp("me").string(), "--held-out", "2"}),
      "leaves no clip to train on", 2));
  EXPECT_TRUE(is_one_error_line(run_cli({"speaker", "build", recordings.string(), "-o", recordings.string()}),
                                "must not be one of the recordings", 2));
  EXPECT_TRUE(is_one_error_line(run_cli({"speaker", "build", recordings.string(), "-o", (recordings / "me").string()}),
                                "nor inside one", 2));
  const std::vector<std::string> ids = sample_ids();
  write_file(temp("list.txt"), "# held out\n" + ids[0] + "\nnosuchclip\n");
  EXPECT_TRUE(is_one_error_line(run_cli({"speaker", "build", recordings.string(), "-o", temp("me").string(),
                                         "--held-out-list", temp("list.txt").string()}),
                                "no clip 'nosuchclip' among the recordings", 2));
  write_file(temp("list.txt"), ids[0] + "\n" + ids[1] + "\n");
  EXPECT_TRUE(is_one_error_line(run_cli({"speaker", "build", recordings.string(), "-o", temp("me").string(),
                                         "--held-out-list", temp("list.txt").string()}),
                                "holds out all 2 usable clips", 2));
}

}  // namespace
}  // namespace lipmotion::testing
