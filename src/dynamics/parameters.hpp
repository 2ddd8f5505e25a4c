// Pieces shared by the models' training and model files: per-phone parameter tables, the
// statistics every model needs from the training tracks, and JSON (de)serialisation with checks.
#pragma once

#include <array>
#include <cmath>
#include <filesystem>
#include <functional>
#include <initializer_list>
#include <random>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "core/feature_matrix.hpp"
#include "phonetics/phone_set.hpp"
#include "track/track.hpp"

namespace lipmotion::dynamics {

// One row per phone (kPhoneCount rows), one column per feature dimension.
using PhoneMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using Parents = std::array<phonetics::PhoneId, phonetics::kPhoneCount>;

inline bool is_fitted(const Parents& parents, phonetics::PhoneId phone) { return parents[phone] == phone; }

// Frames per phone in the tracks.
std::array<std::size_t, phonetics::kPhoneCount> count_frames(std::span<const track::Track> tracks);

// Each dimension's variance over all frames of all tracks, times `fraction` (at least 1e-12):
// the floor under every fitted variance.
Eigen::VectorXd variance_floor(std::span<const track::Track> tracks, double fraction);

// Copies each fitted phone's row to the phones that back off to it.
void fill_backed_off_rows(PhoneMatrix& table, const Parents& parents);

// Per phone: "phones": {"AA": {"field": [...], ...}, ...} for the fitted phones.
void write_rows(nlohmann::json& phones, const char* field, const PhoneMatrix& table, const Parents& parents);
// Reads a field of every fitted phone (d values each, finite, and > 0 when `positive`), then
// fills the backed-off rows. Error naming `source` on anything missing or malformed.
PhoneMatrix read_rows(const nlohmann::json& phones, const char* field, Eigen::Index dim, const Parents& parents,
                      const std::filesystem::path& source, bool positive = false);

// Several tables at once: {"file name", &table} (and for reading, whether values must be > 0).
struct TableField {
  const char* name;
  PhoneMatrix* table;
  bool positive = false;
};
void write_tables(nlohmann::json& phones, std::initializer_list<std::pair<const char*, const PhoneMatrix*>> tables,
                  const Parents& parents);
void read_tables(const nlohmann::json& phones, std::initializer_list<TableField> tables, Eigen::Index dim,
                 const Parents& parents, const std::filesystem::path& source);
// json[key], which must be one of `allowed`.
std::string read_choice(const nlohmann::json& json, const char* key, std::initializer_list<const char*> allowed,
                        const std::filesystem::path& source);

nlohmann::json vector_to_json(const Eigen::Ref<const Eigen::VectorXd>& v);
Eigen::VectorXd vector_from_json(const nlohmann::json& json, Eigen::Index size, const std::string& what,
                                 const std::filesystem::path& source, bool positive = false);

nlohmann::json matrix_to_json(const Eigen::MatrixXd& m);  // an array of rows
Eigen::MatrixXd matrix_from_json(const nlohmann::json& json, Eigen::Index rows, Eigen::Index cols,
                                 const std::string& what, const std::filesystem::path& source);

// Where a learnt generation step (the motion filter, the residual process, the audio
// conditioning) keeps its output: per feature the training tracks' range, widened by a tenth of
// it on either side, so that no generated frame strays far from the faces it was learnt from.
struct OutputBounds {
  Eigen::RowVectorXd low, high;

  // The bounds of `count` training tracks (at least one, all of the same width), track(i) the i-th.
  static OutputBounds of_tracks(std::size_t count, const std::function<const FeatureMatrix&(std::size_t)>& track);
  // "low" and "high" into a model file's entry, and back (Error naming `entry` and the file when
  // they are missing, not finite, of another width or crossed).
  void write(nlohmann::json& json) const;
  static OutputBounds read(const nlohmann::json& json, Eigen::Index dim, const std::string& entry,
                           const std::filesystem::path& source);
};

// The object at json[key]; Error naming the file when it is missing or not an object.
const nlohmann::json& require_object(const nlohmann::json& json, const char* key, const std::filesystem::path& source);
bool read_bool(const nlohmann::json& json, const char* key, const std::filesystem::path& source);

// Count, sum and sum of squares of vectors per phone: the sufficient statistics of diagonal
// Gaussians.
struct PhoneMoments {
  explicit PhoneMoments(Eigen::Index dim);
  template <typename Vector>
  void add(phonetics::PhoneId phone, const Vector& y) {
    count[phone] += 1.0;
    sum.row(phone) += y;
    sum_sq.row(phone) += y.array().square().matrix();
  }
  // Per phone mean and variance (floored) into the rows of fitted phones.
  void estimate(const Parents& parents, const Eigen::VectorXd& floor, PhoneMatrix& mean, PhoneMatrix& variance) const;

  std::array<double, phonetics::kPhoneCount> count{};
  PhoneMatrix sum, sum_sq;
};

// First-frame Gaussians that stay among the real faces: a phone that starts at least
// `min_starts` tracks keeps the mean and spread of its own first frames (`first`); one that
// starts fewer is made up to `min_starts` with the mean and spread of all its frames (`all`),
// the distribution the phone takes in the contexts it was seen in, which is exactly what a
// phone starting no track gets. Rows of fitted phones, then the backed-off rows copied.
void pooled_first_frames(const PhoneMoments& first, const PhoneMoments& all, const Parents& parents,
                         std::size_t min_starts, const Eigen::VectorXd& floor, PhoneMatrix& mean,
                         PhoneMatrix& variance);

inline constexpr double kLog2Pi = 1.8378770664093453;

// Sum of the logs of the values, as a scalar loop: GCC 12 warns falsely inside Eigen's AVX-512
// vectorised log (GCC bug 105593).
template <typename Vector>
double sum_of_logs(const Vector& v) {
  double total = 0.0;
  for (Eigen::Index i = 0; i < v.size(); ++i) total += std::log(v[i]);
  return total;
}

// log N(y; mean, diag(variance)).
template <typename A, typename B, typename C>
double log_normal_diagonal(const A& y, const B& mean, const C& variance) {
  const double d = static_cast<double>(variance.size());
  return -0.5 * (((y - mean).array().square() / variance.array()).sum() + sum_of_logs(variance) + d * kLog2Pi);
}

// Tracks split into at most 8 contiguous chunks, whatever the thread count: each chunk sums
// into its own accumulator and the chunks are added in order, so training results do not
// depend on scheduling or on the number of threads.
class TrackChunks {
 public:
  explicit TrackChunks(std::size_t tracks);
  std::size_t count() const { return bounds_.size() - 1; }
  // body(chunk, first_track, end_track) for every chunk, in parallel.
  void run(unsigned threads, const std::function<void(std::size_t, std::size_t, std::size_t)>& body) const;

 private:
  std::vector<std::size_t> bounds_;
};

// Draws a vector of independent standard normal values.
template <typename Rng>
void standard_normal(Rng& rng, double* out, Eigen::Index n) {
  std::normal_distribution<double> normal(0.0, 1.0);
  for (Eigen::Index i = 0; i < n; ++i) out[i] = normal(rng);
}

}  // namespace lipmotion::dynamics
