// Frame labelling by voting (docs/FORMATS.md, "Frame labelling by voting"): each video frame gets
// the phone that covers the largest part of its interval [t, t + 1/fps).
#pragma once

#include <cstddef>
#include <vector>

#include "core/frame_rate.hpp"
#include "phonetics/alignment.hpp"
#include "phonetics/phone_set.hpp"

namespace lipmotion::phonetics {

// Frames whose start lies before `duration` seconds: ceil(duration * fps) (a frame that starts
// within a nanosecond of the end does not count). 2.98 s at 25 fps -> 75 frames. Error for a
// duration that is not finite or would give more than 10^15 frames.
std::size_t frame_count_for(double duration, FrameRate fps);

// The voted phone of each of `frame_count` frames. `phones` must be ordered and not overlap (as
// read_alignment guarantees); gaps between them are allowed. Per frame, the phone with the
// largest overlap wins; a later phone must cover more than 1 ns more to beat an earlier one, so
// ties (a boundary exactly at a frame's midpoint, up to rounding) go to the earlier phone.
// Uncovered time does not vote: a frame partly covered takes the best covering phone, and only
// a frame no phone touches at all (e.g. beyond the alignment's end, or inside a GRID word, which
// has no phone level) is kNoPhone, written "-".
std::vector<PhoneId> label_frames(const std::vector<PhoneInterval>& phones, FrameRate fps, std::size_t frame_count);
// The frames that start within the alignment's duration, labelled as above.
std::vector<PhoneId> label_frames(const Alignment& alignment, FrameRate fps);

}  // namespace lipmotion::phonetics
