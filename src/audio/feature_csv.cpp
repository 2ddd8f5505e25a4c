#include "audio/feature_csv.hpp"

#include <cmath>
#include <ostream>

#include <fmt/format.h>

#include "core/atomic_file.hpp"
#include "core/error.hpp"

namespace lipmotion::audio {

void write_feature_csv(std::ostream& out, const FeatureMatrix& features, const std::vector<std::string>& columns,
                       double frame_period_seconds) {
  if (static_cast<Eigen::Index>(columns.size()) != features.cols()) {
    throw Error("CSV output: " + std::to_string(columns.size()) + " column names for " +
                std::to_string(features.cols()) + " columns");
  }
  fmt::memory_buffer buffer;
  buffer.append(std::string_view("t"));
  for (const auto& name : columns) fmt::format_to(std::back_inserter(buffer), ",{}", name);
  buffer.push_back('\n');
  // Milliseconds suffice for the usual frame periods (10 ms); finer periods get microseconds.
  const double milliseconds = frame_period_seconds * 1000.0;
  const int decimals = std::abs(milliseconds - std::round(milliseconds)) < 1e-9 ? 3 : 6;
  for (Eigen::Index t = 0; t < features.rows(); ++t) {
    fmt::format_to(std::back_inserter(buffer), "{:.{}f}", static_cast<double>(t) * frame_period_seconds, decimals);
    // Float precision is what the analysis carries; {:.7g} keeps all of it.
    for (Eigen::Index j = 0; j < features.cols(); ++j)
      fmt::format_to(std::back_inserter(buffer), ",{:.7g}", features(t, j));
    buffer.push_back('\n');
  }
  out.write(buffer.data(), static_cast<std::streamsize>(buffer.size()));
}

void write_feature_csv(const std::filesystem::path& path, const FeatureMatrix& features,
                       const std::vector<std::string>& columns, double frame_period_seconds) {
  write_atomically(path, [&](std::ostream& out) { write_feature_csv(out, features, columns, frame_period_seconds); });
}

}  // namespace lipmotion::audio
