// A speech corpus (docs/FORMATS.md, "Speech corpus"): folders of media files, searched recursively, each with a
// transcript of the same stem, ID.txt (plain words), a GRID ID.align, or an alignment ID.json /
// ID.TextGrid (docs/FORMATS.md, "Alignments"; their word times teach boundary corrections), beside it or in a
// transcripts folder. A split file can select the utterances of one role ("train", "test").
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace lipmotion::align {

struct CorpusOptions {
  std::vector<std::filesystem::path> roots;  // folders or single media files
  std::filesystem::path transcripts;  // optional folder searched (recursively) for ID.txt / .align / .json / .TextGrid
  std::filesystem::path split;        // optional `ID<TAB>ROLE` lines (# comments)
  std::string role;                   // with `split`: keep only this role
  void validate() const;
};

struct CorpusEntry {
  std::string id;
  std::filesystem::path media;
  std::filesystem::path transcript;
};

// Every media file of the corpus (those the split selects) in ID order, with its transcript or an
// empty one: for callers that look for other transcripts (a long recording's subtitles) or report
// the missing ones themselves. Error when two media files share an ID or when the split names an
// ID not found.
std::vector<CorpusEntry> list_corpus(const CorpusOptions& options);

// list_corpus()'s entries that have a transcript. Media without one are left out with a warning;
// Error when nothing is left.
std::vector<CorpusEntry> find_corpus(const CorpusOptions& options);

bool is_media_file(const std::filesystem::path& path);

// Whether a transcript is plain words (.txt), not an alignment file with times.
bool is_plain_text_transcript(const std::filesystem::path& transcript);

// The words of a transcript: .txt normalised as text, or the words of any alignment file.
std::vector<std::string> transcript_words(const std::filesystem::path& transcript);

}  // namespace lipmotion::align
