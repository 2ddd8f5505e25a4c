// Frame-synchronous tracks on disk: `*.track.csv` (docs/FORMATS.md, "Tracks").
//
//     # fps=25            `# key=value` lines first; fps here or given by the caller
//     # source=clip.mpg   other keys are kept in Track::metadata, in order
//     frame,t,phone,y0,…,y{d-1}
//     0,0.000000,SIL,0.1234,…
//
// `t` is written with 6 decimals and read with a tolerance of min(1 ms, a quarter frame), so
// files written by hand or by other tools with 3 decimals read too. Features are written in the
// shortest form that reads back as the same double (std::to_chars), so write-then-read is
// lossless. A track may have no feature columns (d = 0: `frame,t,phone`): that is how frame
// labels alone are stored (`lipmotion labels … -o X.track.csv` or `X.frames.csv`).
// Reading is strict; each error names the file and line: missing fps, a header other than
// `frame,t,phone,y0..`, frame numbers not 0,1,2…, t not frame/fps, unknown phone labels (`-` is
// "no label"), a different number of columns, numbers that do not parse or are NaN/inf, and a
// file with no frames.
#pragma once

#include <cstddef>
#include <filesystem>
#include <optional>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include "core/frame_rate.hpp"
#include "track/track.hpp"

namespace lipmotion::track {

using TrackMetadata = std::vector<std::pair<std::string, std::string>>;

// `fps` is used when the file has no `# fps=` line; when both are there they must agree.
Track read_track(const std::filesystem::path& file, std::optional<FrameRate> fps = {});
// Written atomically. Error when phones and feature rows differ in number or a value is not
// finite (nothing is written then).
void write_track(const std::filesystem::path& file, const Track& track);

// Writes a track row by row, e.g. to stdout as frames are made (`lipmotion stream`). The
// comment lines and the header are written at construction; rows must come in frame order
// 0, 1, 2 …. Each row goes to the stream in one write; flushing is the caller's choice.
class TrackWriter {
 public:
  TrackWriter(std::ostream& out, FrameRate fps, Eigen::Index dim, const TrackMetadata& metadata = {});
  // `features` points to dim() values. Error for a frame out of order or a non-finite value.
  void write(std::size_t frame, phonetics::PhoneId phone, const double* features);
  std::size_t frames_written() const { return next_frame_; }
  Eigen::Index dim() const { return dim_; }

 private:
  std::ostream& out_;
  FrameRate fps_;
  Eigen::Index dim_;
  std::size_t next_frame_ = 0;
  std::string row_;
};

// Each path is a track file or a folder whose `*.track.csv` files (not recursive, sorted by
// name) are taken; the files are read in parallel, returned in that order.
std::vector<std::filesystem::path> expand_track_paths(const std::vector<std::filesystem::path>& paths);
std::vector<Track> read_tracks(const std::vector<std::filesystem::path>& paths, std::optional<FrameRate> fps = {});

}  // namespace lipmotion::track
