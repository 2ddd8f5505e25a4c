#include "survey/pool.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "core/parallel.hpp"
#include "core/text.hpp"
#include "media/audio_decoder.hpp"
#include "media/video_decoder.hpp"
#include "survey/design.hpp"

namespace lipmotion::survey {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr const char* kFormat = "lipmotion-survey";
constexpr int kVersion = 1;
// Videos of one clip are meant to share its sound; longer gaps mean the pool was built wrongly.
constexpr double kDurationTolerance = 0.5;

// What browsers' <video> plays without plug-ins.
const std::map<std::string, std::string>& playable_types() {
  static const std::map<std::string, std::string> types = {
      {".mp4", "video/mp4"}, {".m4v", "video/mp4"}, {".webm", "video/webm"}, {".ogv", "video/ogg"}};
  return types;
}

bool is_name(std::string_view s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
  });
}

void check_names(const PoolVideo& video, const fs::path& source) {
  if (!is_name(video.clip) || !is_name(video.method))
    throw Error(fmt::format("clip '{}' and method '{}' must be letters, digits, '_' or '-'", video.clip, video.method),
                source);
}

std::vector<PoolVideo> read_folder(const fs::path& folder) {
  std::vector<PoolVideo> videos;
  std::error_code error;
  for (const auto& entry : fs::directory_iterator(folder, error)) {
    const fs::path& file = entry.path();
    if (!entry.is_regular_file() || !playable_types().contains(to_lower(file.extension().string()))) continue;
    const fs::path stem = file.stem();  // CLIP.METHOD
    if (!stem.has_extension())
      throw Error("a pool video is named CLIP.METHOD" + file.extension().string() + " (e.g. bbie9s.dpds.mp4)", file);
    PoolVideo video{stem.stem().string(), stem.extension().string().substr(1), file};
    check_names(video, file);
    videos.push_back(std::move(video));
  }
  if (error) throw Error("cannot list the pool folder: " + error.message(), folder);
  return videos;
}

std::vector<PoolVideo> read_manifest(const fs::path& manifest) {
  const std::string text = read_file(manifest);
  std::vector<PoolVideo> videos;
  bool header_seen = false;
  std::size_t line_number = 0;
  for (const std::string_view raw : split(text, '\n')) {
    ++line_number;
    const std::string_view line = trim(raw);
    if (line.empty() || line.front() == '#') continue;
    std::vector<std::string_view> fields = split(line, ',');
    for (std::string_view& field : fields) field = trim(field);
    const auto where = [&] { return fs::path(fmt::format("{}:{}", manifest.string(), line_number)); };
    if (!header_seen) {
      if (fields.size() != 3 || fields[0] != "clip" || fields[1] != "method" || fields[2] != "file")
        throw Error("a pool manifest starts with the header 'clip,method,file'", where());
      header_seen = true;
      continue;
    }
    if (fields.size() != 3 || fields[2].empty()) throw Error("expected 'clip,method,file'", where());
    fs::path file{std::string(fields[2])};
    if (file.is_relative()) file = manifest.parent_path() / file;
    PoolVideo video{std::string(fields[0]), std::string(fields[1]), file};
    check_names(video, where());
    videos.push_back(std::move(video));
  }
  if (!header_seen) throw Error("an empty pool manifest (expected the header 'clip,method,file')", manifest);
  return videos;
}

// The methods to test: those asked for, in that order, or every one in the pool with "real"
// (the original track) first, as the paper's table lists reality among the methods.
std::vector<std::string> chosen_methods(const std::vector<PoolVideo>& pool, const PrepareOptions& options) {
  std::set<std::string> present;
  for (const PoolVideo& video : pool) present.insert(video.method);
  if (options.methods.empty()) {
    std::vector<std::string> methods(present.begin(), present.end());
    std::stable_partition(methods.begin(), methods.end(), [](const std::string& m) { return m == "real"; });
    return methods;
  }
  for (const std::string& method : options.methods)
    if (!present.contains(method))
      throw Error(fmt::format("the pool has no '{}' videos (it has: {})", method, fmt::join(present, ", ")),
                  options.pool);
  return options.methods;
}

// Opens the video and its sound with FFmpeg: a file a browser could not play, or one without
// the clip's sound, would spoil the test only when a participant reaches it.
void probe(SurveyVideo& video) {
  const std::string extension = to_lower(video.file.extension().string());
  if (!playable_types().contains(extension))
    throw Error("browsers play only .mp4, .m4v, .webm and .ogv videos", video.file);
  std::error_code error;
  video.bytes = fs::file_size(video.file, error);
  if (error) throw Error("cannot read the video: " + error.message(), video.file);
  const media::VideoDecoder decoder(video.file);
  video.seconds = decoder.duration();
  if (!(video.seconds > 0.0))
    video.seconds = static_cast<double>(decoder.frame_count_estimate()) / decoder.frame_rate().value();
  try {
    media::decode_audio(video.file);
  } catch (const Error&) {
    std::throw_with_nested(Error("every video of the test carries its clip's original sound", video.file));
  }
}

json to_json(const Survey& survey, const fs::path& folder) {
  json videos = json::array();
  for (const SurveyVideo& video : survey.videos) {
    const fs::path relative = fs::relative(video.file, folder);
    videos.push_back({{"id", video.id},
                      {"clip", video.clip},
                      {"method", video.method},
                      {"file", (relative.empty() ? video.file : relative).generic_string()},
                      {"bytes", video.bytes},
                      {"seconds", std::round(video.seconds * 1000.0) / 1000.0}});
  }
  return {{"format", kFormat},         {"version", kVersion},   {"test_id", survey.test_id}, {"seed", survey.seed},
          {"methods", survey.methods}, {"clips", survey.clips}, {"videos", videos}};
}

}  // namespace

std::vector<PoolVideo> read_pool(const fs::path& source) {
  std::error_code error;
  if (!fs::exists(source, error)) throw Error("no such pool folder or manifest", source);
  std::vector<PoolVideo> videos = fs::is_directory(source, error) ? read_folder(source) : read_manifest(source);
  if (videos.empty()) throw Error("the pool holds no videos (CLIP.METHOD.mp4, .webm or .ogv)", source);
  std::sort(videos.begin(), videos.end(), [](const PoolVideo& a, const PoolVideo& b) {
    return std::tie(a.clip, a.method) < std::tie(b.clip, b.method);
  });
  for (std::size_t i = 1; i < videos.size(); ++i)
    if (videos[i].clip == videos[i - 1].clip && videos[i].method == videos[i - 1].method)
      throw Error(fmt::format("two videos of clip '{}' by method '{}': {} and {}", videos[i].clip, videos[i].method,
                              videos[i - 1].file.string(), videos[i].file.string()),
                  source);
  return videos;
}

const SurveyVideo& Survey::video(const std::string& clip, const std::string& method) const {
  for (const SurveyVideo& v : videos)
    if (v.clip == clip && v.method == method) return v;
  throw Error(fmt::format("the test has no video of clip '{}' by method '{}'", clip, method));
}

const SurveyVideo* Survey::find_video(const std::string& id) const {
  for (const SurveyVideo& v : videos)
    if (v.id == id) return &v;
  return nullptr;
}

void PrepareOptions::validate() const {
  if (pool.empty()) throw UsageError("survey prepare needs a pool folder or manifest");
  if (output.empty()) throw UsageError("survey prepare needs an output test file (-o survey.json)");
  std::set<std::string> seen;
  for (const std::string& method : methods)
    if (!seen.insert(method).second) throw UsageError(fmt::format("--methods lists '{}' twice", method));
  if (!methods.empty() && methods.size() < 2) throw UsageError("--methods needs at least two methods to compare");
}

Survey prepare_survey(const PrepareOptions& options) {
  options.validate();
  const std::vector<PoolVideo> pool = read_pool(options.pool);
  Survey survey;
  survey.test_id = random_token(8);
  survey.seed = options.seed;
  survey.methods = chosen_methods(pool, options);
  if (survey.methods.size() < 2)
    throw Error(fmt::format("the pool has videos of only one method ('{}'): a test compares at least two",
                            survey.methods.front()),
                options.pool);
  const std::set<std::string> wanted(survey.methods.begin(), survey.methods.end());
  std::map<std::string, std::set<std::string>> methods_of_clip;
  for (const PoolVideo& video : pool) {
    methods_of_clip[video.clip].insert(video.method);
    if (wanted.contains(video.method))
      survey.videos.push_back(
          {random_token(8), video.clip, video.method, fs::absolute(video.file).lexically_normal(), 0, 0.0});
  }
  std::vector<std::string> incomplete;
  for (const auto& [clip, methods] : methods_of_clip) {
    std::vector<std::string> missing;
    for (const std::string& method : survey.methods)
      if (!methods.contains(method)) missing.push_back(method);
    if (missing.empty())
      survey.clips.push_back(clip);
    else
      incomplete.push_back(fmt::format("{} (no {})", clip, fmt::join(missing, ", ")));
  }
  if (!incomplete.empty())
    throw Error(fmt::format("every clip needs a video by every method; missing: {}", fmt::join(incomplete, "; ")),
                options.pool);

  std::vector<fs::path> inputs;
  for (const SurveyVideo& video : survey.videos) inputs.push_back(video.file);
  if (!fs::is_directory(options.pool)) inputs.push_back(options.pool);
  ensure_not_an_input(options.output, inputs);

  parallel_for(survey.videos.size(), [&](std::size_t i) { probe(survey.videos[i]); });
  for (const std::string& clip : survey.clips) {
    double shortest = INFINITY, longest = 0.0;
    for (const SurveyVideo& video : survey.videos)
      if (video.clip == clip) shortest = std::min(shortest, video.seconds), longest = std::max(longest, video.seconds);
    if (longest - shortest > kDurationTolerance)
      warn("the videos of clip '{}' last from {:.2f} s to {:.2f} s: do they share the clip's sound?", clip, shortest,
           longest);
  }

  const fs::path folder = fs::absolute(options.output).parent_path();
  ensure_directory(folder);
  write_text_atomically(options.output, to_json(survey, folder).dump(1) + "\n");
  return survey;
}

Survey load_survey(const fs::path& file_or_folder) {
  std::error_code error;
  const fs::path file = fs::is_directory(file_or_folder, error) ? file_or_folder / "survey.json" : file_or_folder;
  const std::string text = read_file(file);
  Survey survey;
  try {
    const json root = json::parse(text);
    if (!root.is_object() || root.value("format", "") != kFormat)
      throw Error("not a lipmotion test file (made by lipmotion survey prepare)", file);
    if (root.at("version").get<int>() != kVersion)
      throw Error(
          fmt::format("test file version {} (this lipmotion reads {})", root.at("version").get<int>(), kVersion), file);
    survey.test_id = root.at("test_id").get<std::string>();
    survey.seed = root.at("seed").get<std::uint64_t>();
    survey.methods = root.at("methods").get<std::vector<std::string>>();
    survey.clips = root.at("clips").get<std::vector<std::string>>();
    const fs::path folder = fs::absolute(file).parent_path();
    for (const json& v : root.at("videos")) {
      SurveyVideo video{v.at("id").get<std::string>(),       v.at("clip").get<std::string>(),
                        v.at("method").get<std::string>(),   fs::path(v.at("file").get<std::string>()),
                        v.at("bytes").get<std::uintmax_t>(), v.at("seconds").get<double>()};
      if (video.file.is_relative()) video.file = (folder / video.file).lexically_normal();
      survey.videos.push_back(std::move(video));
    }
  } catch (const json::exception& e) {
    throw Error(std::string("not a valid test file: ") + e.what(), file);
  }
  // The design draws every (clip, method) of the lists: check now, not when a participant gets there.
  try {
    make_design(survey.methods, survey.clips, survey.seed);
    std::set<std::string> ids;
    for (const SurveyVideo& video : survey.videos)
      if (!ids.insert(video.id).second || !is_name(video.id))
        throw Error("a video id is repeated or malformed: " + video.id);
    for (const std::string& clip : survey.clips)
      for (const std::string& method : survey.methods) require_readable_file(survey.video(clip, method).file);
  } catch (const Error&) {
    std::throw_with_nested(Error("an inconsistent test file", file));
  }
  return survey;
}

std::string video_content_type(const fs::path& file) {
  const auto found = playable_types().find(to_lower(file.extension().string()));
  return found == playable_types().end() ? "application/octet-stream" : found->second;
}

}  // namespace lipmotion::survey
