#include "align/corpus.hpp"

#include <algorithm>
#include <array>
#include <map>
#include <set>
#include <string_view>
#include <system_error>

#include "core/error.hpp"
#include "core/log.hpp"
#include "core/text.hpp"
#include "phonetics/label_io.hpp"
#include "phonetics/lexicon.hpp"

namespace lipmotion::align {
namespace fs = std::filesystem;
namespace {

constexpr std::array<std::string_view, 17> kMediaExtensions = {".mpg",  ".mpeg", ".mp4", ".m4v",  ".mov", ".mkv",
                                                               ".webm", ".avi",  ".wav", ".flac", ".mp3", ".ogg",
                                                               ".opus", ".m4a",  ".aac", ".wma",  ".aiff"};

// Transcript kinds in order of preference: plain words, then alignments (whose word times also
// teach the aligner its boundary corrections).
constexpr std::array<std::string_view, 4> kTranscriptExtensions = {".txt", ".align", ".json", ".textgrid"};

int transcript_rank(const fs::path& path) {
  const std::string ext = to_lower(path.extension().string());
  const auto it = std::find(kTranscriptExtensions.begin(), kTranscriptExtensions.end(), ext);
  return it == kTranscriptExtensions.end() ? -1 : static_cast<int>(it - kTranscriptExtensions.begin());
}

std::vector<fs::path> files_under(const fs::path& root) {
  std::vector<fs::path> files;
  std::error_code ec;
  if (fs::is_regular_file(root, ec)) return {root};
  if (!fs::is_directory(root, ec)) throw Error("not a file or folder", root);
  for (fs::recursive_directory_iterator it(root, fs::directory_options::follow_directory_symlink, ec), end; it != end;
       it.increment(ec)) {
    if (ec) throw Error("cannot list folder: " + ec.message(), root);
    if (it->is_regular_file(ec)) files.push_back(it->path());
  }
  if (ec) throw Error("cannot list folder: " + ec.message(), root);
  std::sort(files.begin(), files.end());
  return files;
}

// ID -> transcript, the preferred kind winning.
void add_transcripts(const std::vector<fs::path>& files, std::map<std::string, fs::path>& found) {
  for (const fs::path& f : files) {
    const int rank = transcript_rank(f);
    if (rank < 0) continue;
    const std::string id = f.stem().string();
    const auto it = found.find(id);
    if (it == found.end() || rank < transcript_rank(it->second)) found[id] = f;
  }
}

std::map<std::string, std::string> read_split(const fs::path& split) {
  std::map<std::string, std::string> roles;
  const std::string text = read_file(split);
  std::size_t line_number = 0;
  for (std::string_view line : lipmotion::split(text, '\n')) {
    ++line_number;
    line = trim(line);
    if (line.empty() || line.front() == '#') continue;
    const auto fields = split_whitespace(line);
    if (fields.size() < 2) throw Error("line " + std::to_string(line_number) + ": expected `ID ROLE`", split);
    roles[std::string(fields[0])] = std::string(fields[1]);
  }
  if (roles.empty()) throw Error("the split file lists no utterances", split);
  return roles;
}

}  // namespace

void CorpusOptions::validate() const {
  if (roots.empty()) throw UsageError("no corpus folder given");
  if (split.empty() != role.empty()) throw UsageError("--split and --role go together");
}

bool is_media_file(const fs::path& path) {
  const std::string ext = to_lower(path.extension().string());
  return std::find(kMediaExtensions.begin(), kMediaExtensions.end(), ext) != kMediaExtensions.end();
}

std::vector<CorpusEntry> list_corpus(const CorpusOptions& options) {
  options.validate();
  std::map<std::string, fs::path> media;
  std::map<std::string, fs::path> beside;  // transcripts in the corpus folders
  for (const fs::path& root : options.roots) {
    const std::vector<fs::path> files = files_under(root);
    add_transcripts(files, beside);
    for (const fs::path& f : files) {
      if (!is_media_file(f)) continue;
      const std::string id = f.stem().string();
      const auto [it, inserted] = media.emplace(id, f);
      if (!inserted && it->second != f)
        throw Error("two media files have the same ID '" + id + "': " + it->second.string() + " and " + f.string(),
                    root);
    }
  }
  std::map<std::string, fs::path> elsewhere;
  if (!options.transcripts.empty()) add_transcripts(files_under(options.transcripts), elsewhere);

  std::map<std::string, std::string> roles;
  if (!options.split.empty()) roles = read_split(options.split);
  std::vector<CorpusEntry> entries;
  for (const auto& [id, path] : media) {
    if (!roles.empty()) {
      const auto role = roles.find(id);
      if (role == roles.end() || role->second != options.role) continue;
    }
    // Beside the media file first, then the transcripts folder, then anywhere in the corpus.
    fs::path transcript;
    if (const auto b = beside.find(id); b != beside.end() && b->second.parent_path() == path.parent_path())
      transcript = b->second;
    if (transcript.empty()) {
      if (const auto it = elsewhere.find(id); it != elsewhere.end())
        transcript = it->second;
      else if (const auto b = beside.find(id); b != beside.end())
        transcript = b->second;
    }
    entries.push_back(CorpusEntry{id, path, transcript});
  }
  for (const auto& [id, role] : roles)
    if (role == options.role && !media.contains(id))
      throw Error("the split lists '" + id + "' as " + role + ", but no media file has that ID", options.split);
  return entries;
}

std::vector<CorpusEntry> find_corpus(const CorpusOptions& options) {
  std::vector<CorpusEntry> entries = list_corpus(options);
  std::size_t missing = 0;
  std::erase_if(entries, [&](const CorpusEntry& entry) {
    if (!entry.transcript.empty()) return false;
    if (missing++ < 5)
      warn("{}: no transcript ({}.txt, .align, .json or .TextGrid), left out", entry.media.string(), entry.id);
    return true;
  });
  if (missing > 5) warn("{} media files in all have no transcript", missing);
  if (entries.empty()) throw Error("no media file with a transcript found", options.roots.front());
  return entries;
}

bool is_plain_text_transcript(const fs::path& transcript) { return transcript_rank(transcript) == 0; }

std::vector<std::string> transcript_words(const fs::path& transcript) {
  if (is_plain_text_transcript(transcript)) return phonetics::normalize_words(read_file(transcript));
  std::vector<std::string> words;
  for (const phonetics::WordInterval& w : phonetics::read_alignment(transcript).words) words.push_back(w.word);
  return words;
}

}  // namespace lipmotion::align
