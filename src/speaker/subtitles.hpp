// Subtitles as transcripts: one long recording with a SubRip (.srt) or WebVTT (.vtt) file beside
// it is cut into utterances at its cues (segments.hpp).
//
//   SubRip:  1                                    WebVTT:  WEBVTT
//            00:00:01,000 --> 00:00:03,500                 (header lines, blank line)
//            Bin blue at F two now.                        00:01.000 --> 00:03.500 align:start
//            (blank line)                                  <v Ann>Bin blue at F two now.
//
// A cue's text lines are joined with spaces; markup (<i>, <v Ann>, {\an8}), sound descriptions in
// brackets ([music], (laughs)) and the entities &amp; &lt; &gt; &nbsp; are taken out, and a cue left
// with no words is skipped. WebVTT NOTE, STYLE and REGION blocks and cue identifiers are skipped.
// Errors name the file and line: a time that does not parse, an end before its start, a cue text
// with no timing line, a WebVTT file without its WEBVTT header.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace lipmotion::speaker {

struct Cue {
  double start = 0, end = 0;  // seconds from the start of the recording
  std::string text;           // the words, markup removed
};

bool is_subtitle_file(const std::filesystem::path& path);  // .srt or .vtt

std::vector<Cue> parse_srt(std::string_view text, const std::filesystem::path& file);
std::vector<Cue> parse_vtt(std::string_view text, const std::filesystem::path& file);
// By the extension.
std::vector<Cue> read_subtitles(const std::filesystem::path& file);

}  // namespace lipmotion::speaker
