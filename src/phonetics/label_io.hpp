// Alignment files (docs/FORMATS.md, "Alignments"), the format chosen by the extension (case-insensitive):
//   .json      the alignment JSON: audio, duration, words with their phones, phones, [score]
//   .lab       HTK label file: `start end PHONE [score]` a line, times in 100 ns units. Written
//              with phones only (words are dropped). Read also with HVite's word auxiliary label
//              `start end PHONE [score] WORD [score]` on a word's first phone, which gives the
//              words; without those, no words. The times-less HTK form (a transcription) is
//              rejected: there is nothing to align frames with.
//   .TextGrid  Praat TextGrid, long form written, long and short form read (UTF-8 or UTF-16),
//              interval tiers "words" and "phones" ("phones" required). In the phones tier an
//              empty interval is silence (as Praat users and the Montreal Forced Aligner leave
//              them) and "-" is a gap (no phone known); in the words tier empty, "sil" and "sp"
//              intervals are not words. A word's phones are the phones inside its interval.
//   .align     GRID's word alignment (read only): `start end word`, times in 1/25000 s; "sil"
//              and "sp" are silence. GRID has no phone level: `words` holds the spoken words with
//              empty `phones`, and `phones` holds only the SIL intervals, leaving gaps where the
//              words are (frames inside them vote to "-").
// Reading is strict and every error names the file and, where there is one, the line: times
// negative, not finite, empty or reversed intervals, intervals out of order or overlapping,
// unknown phone labels, truncated files, a different format than the extension says, non-UTF-8
// bytes. Gaps between phones are allowed (frame voting handles them).
#pragma once

#include <filesystem>
#include <optional>

#include "phonetics/alignment.hpp"

namespace lipmotion::phonetics {

enum class AlignmentFormat { json, htk_lab, textgrid, grid_align };

// The format the file's extension names, or nullopt.
std::optional<AlignmentFormat> alignment_format_for(const std::filesystem::path& file);
bool can_write(AlignmentFormat format);  // all but grid_align

Alignment read_alignment(const std::filesystem::path& file);
// Written atomically. UsageError for an extension that is not .json, .lab or .TextGrid.
void write_alignment(const std::filesystem::path& file, const Alignment& alignment);

}  // namespace lipmotion::phonetics
