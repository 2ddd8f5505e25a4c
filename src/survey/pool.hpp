// The test's material: a pool of videos, one per (clip, method). The videos of one clip share its
// original sound and differ only in how the face was made (real track, dpds, slds, brand …).
//
// `survey prepare` reads a pool, either
//   - a folder of CLIP.METHOD.mp4 files (also .webm, .ogv: what browsers play), or
//   - a manifest CSV with the header `clip,method,file` (files relative to the manifest),
// checks it (every clip has every method; each file is a video with sound that FFmpeg reads) and
// writes the test file (survey.json), which `survey serve` runs:
//   {"format": "lipmotion-survey", "version": 1, "test_id": "…", "seed": 1,
//    "methods": ["real", "dpds", …], "clips": ["bbie9s", …],
//    "videos": [{"id": "…", "clip": "bbie9s", "method": "real", "file": "bbie9s.real.mp4",
//                "bytes": 123456, "seconds": 3.0}, …]}
// Each video's id is a random token: the pages name videos only by it (the test is blind).
// Files are relative to the test file's folder.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace lipmotion::survey {

inline constexpr std::uint64_t kDefaultSeed = 1;

struct PoolVideo {
  std::string clip;
  std::string method;
  std::filesystem::path file;
};

// The videos of a pool folder or manifest, sorted by clip then method. Error naming the file for
// a video whose name is not CLIP.METHOD.EXT, a malformed manifest, a duplicate (clip, method), or
// an empty pool.
std::vector<PoolVideo> read_pool(const std::filesystem::path& folder_or_manifest);

struct SurveyVideo {
  std::string id;  // opaque: what the pages and URLs show
  std::string clip;
  std::string method;
  std::filesystem::path file;  // absolute once loaded
  std::uintmax_t bytes = 0;
  double seconds = 0.0;
};

struct Survey {
  std::string test_id;
  std::uint64_t seed = kDefaultSeed;
  std::vector<std::string> methods;  // in the order the reports list them
  std::vector<std::string> clips;
  std::vector<SurveyVideo> videos;

  const SurveyVideo& video(const std::string& clip, const std::string& method) const;
  const SurveyVideo* find_video(const std::string& id) const;
  // Pairs each participant judges: every ordered pair of distinct methods once.
  std::size_t pairs_per_participant() const { return methods.size() * (methods.size() - 1); }
};

struct PrepareOptions {
  std::filesystem::path pool;         // folder or manifest CSV
  std::filesystem::path output;       // the test file (survey.json)
  std::vector<std::string> methods;   // those to test, in this order; empty: all (real first)
  std::uint64_t seed = kDefaultSeed;  // of the participants' designs
  void validate() const;
};

// Reads and checks the pool and writes the test file atomically. Error (naming the file) when a
// clip lacks a method, a method asked for is not in the pool, fewer than two methods remain, or a
// video is unreadable, silent, or not a format browsers play.
Survey prepare_survey(const PrepareOptions& options);

// Reads a test file (or a folder holding survey.json); Error naming the file when it is missing,
// not a lipmotion test, inconsistent, or one of its videos is missing.
Survey load_survey(const std::filesystem::path& file_or_folder);

// The MIME type a browser needs for a video file, from its extension (video/mp4 …).
std::string video_content_type(const std::filesystem::path& file);

}  // namespace lipmotion::survey
