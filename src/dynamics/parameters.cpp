#include "dynamics/parameters.hpp"

#include <algorithm>
#include <cmath>

#include "core/error.hpp"
#include "core/parallel.hpp"

namespace lipmotion::dynamics {

std::array<std::size_t, phonetics::kPhoneCount> count_frames(std::span<const track::Track> tracks) {
  std::array<std::size_t, phonetics::kPhoneCount> counts{};
  for (const track::Track& track : tracks)
    for (const phonetics::PhoneId phone : track.phones) ++counts[phone];
  return counts;
}

Eigen::VectorXd variance_floor(std::span<const track::Track> tracks, double fraction) {
  const Eigen::Index d = tracks.front().dim();
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(d);
  Eigen::VectorXd sum_sq = Eigen::VectorXd::Zero(d);
  double n = 0.0;
  for (const track::Track& track : tracks) {
    sum += track.features.colwise().sum().transpose();
    sum_sq += track.features.array().square().matrix().colwise().sum().transpose();
    n += static_cast<double>(track.frames());
  }
  const Eigen::VectorXd mean = sum / n;
  const Eigen::VectorXd variance = (sum_sq / n - mean.cwiseProduct(mean)).cwiseMax(0.0);
  return (variance * fraction).cwiseMax(1e-12);
}

void fill_backed_off_rows(PhoneMatrix& table, const Parents& parents) {
  for (std::size_t p = 0; p < phonetics::kPhoneCount; ++p)
    if (parents[p] != p) table.row(static_cast<Eigen::Index>(p)) = table.row(parents[p]);
}

PhoneMoments::PhoneMoments(Eigen::Index dim)
    : sum(PhoneMatrix::Zero(static_cast<Eigen::Index>(phonetics::kPhoneCount), dim)),
      sum_sq(PhoneMatrix::Zero(static_cast<Eigen::Index>(phonetics::kPhoneCount), dim)) {}

void PhoneMoments::estimate(const Parents& parents, const Eigen::VectorXd& floor, PhoneMatrix& mean,
                            PhoneMatrix& variance) const {
  mean = PhoneMatrix::Zero(sum.rows(), sum.cols());
  variance = PhoneMatrix::Zero(sum.rows(), sum.cols());
  for (std::size_t p = 0; p < phonetics::kPhoneCount; ++p) {
    if (!is_fitted(parents, static_cast<phonetics::PhoneId>(p)) || count[p] == 0.0) continue;
    const auto row = static_cast<Eigen::Index>(p);
    mean.row(row) = sum.row(row) / count[p];
    variance.row(row) =
        (sum_sq.row(row) / count[p] - mean.row(row).cwiseProduct(mean.row(row))).cwiseMax(floor.transpose());
  }
  fill_backed_off_rows(mean, parents);
  fill_backed_off_rows(variance, parents);
}

void pooled_first_frames(const PhoneMoments& first, const PhoneMoments& all, const Parents& parents,
                         std::size_t min_starts, const Eigen::VectorXd& floor, PhoneMatrix& mean,
                         PhoneMatrix& variance) {
  mean = PhoneMatrix::Zero(first.sum.rows(), first.sum.cols());
  variance = PhoneMatrix::Zero(first.sum.rows(), first.sum.cols());
  for (std::size_t p = 0; p < phonetics::kPhoneCount; ++p) {
    if (!is_fitted(parents, static_cast<phonetics::PhoneId>(p)) || all.count[p] == 0.0) continue;
    const auto row = static_cast<Eigen::Index>(p);
    const double own = first.count[p];
    const double borrowed = std::max(0.0, static_cast<double>(min_starts) - own);
    const double weight = borrowed / all.count[p];
    const double n = own + borrowed;
    mean.row(row) = (first.sum.row(row) + weight * all.sum.row(row)) / n;
    const Eigen::RowVectorXd second = (first.sum_sq.row(row) + weight * all.sum_sq.row(row)) / n;
    variance.row(row) = (second - mean.row(row).cwiseProduct(mean.row(row))).cwiseMax(floor.transpose());
  }
  fill_backed_off_rows(mean, parents);
  fill_backed_off_rows(variance, parents);
}

TrackChunks::TrackChunks(std::size_t tracks) {
  const std::size_t chunks = std::max<std::size_t>(1, std::min<std::size_t>(8, tracks));
  for (std::size_t c = 0; c <= chunks; ++c) bounds_.push_back(c * tracks / chunks);
}

void TrackChunks::run(unsigned threads, const std::function<void(std::size_t, std::size_t, std::size_t)>& body) const {
  parallel_for(
      count(), [&](std::size_t c) { body(c, bounds_[c], bounds_[c + 1]); }, threads);
}

nlohmann::json vector_to_json(const Eigen::Ref<const Eigen::VectorXd>& v) {
  nlohmann::json array = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) array.push_back(v[i]);
  return array;
}

Eigen::VectorXd vector_from_json(const nlohmann::json& json, Eigen::Index size, const std::string& what,
                                 const std::filesystem::path& source, bool positive) {
  if (!json.is_array() || static_cast<Eigen::Index>(json.size()) != size)
    throw Error(what + ": expected an array of " + std::to_string(size) + " numbers", source);
  Eigen::VectorXd v(size);
  for (Eigen::Index i = 0; i < size; ++i) {
    const nlohmann::json& item = json[static_cast<std::size_t>(i)];
    if (!item.is_number()) throw Error(what + ": element " + std::to_string(i) + " is not a number", source);
    v[i] = item.get<double>();
    if (!std::isfinite(v[i]) || (positive && v[i] <= 0.0))
      throw Error(
          what + ": element " + std::to_string(i) + (positive ? " must be a positive number" : " is not finite"),
          source);
  }
  return v;
}

OutputBounds OutputBounds::of_tracks(std::size_t count, const std::function<const FeatureMatrix&(std::size_t)>& track) {
  OutputBounds bounds{track(0).colwise().minCoeff(), track(0).colwise().maxCoeff()};
  for (std::size_t i = 1; i < count; ++i) {
    bounds.low = bounds.low.cwiseMin(track(i).colwise().minCoeff());
    bounds.high = bounds.high.cwiseMax(track(i).colwise().maxCoeff());
  }
  const Eigen::RowVectorXd margin = 0.1 * (bounds.high - bounds.low);
  bounds.low -= margin;
  bounds.high += margin;
  return bounds;
}

void OutputBounds::write(nlohmann::json& json) const {
  json["low"] = vector_to_json(low.transpose());
  json["high"] = vector_to_json(high.transpose());
}

OutputBounds OutputBounds::read(const nlohmann::json& json, Eigen::Index dim, const std::string& entry,
                                const std::filesystem::path& source) {
  OutputBounds bounds{vector_from_json(json.value("low", nlohmann::json()), dim, entry + " low", source).transpose(),
                      vector_from_json(json.value("high", nlohmann::json()), dim, entry + " high", source).transpose()};
  if ((bounds.low.array() > bounds.high.array()).any())
    throw Error("\"" + entry + "\": a low bound lies above its high bound", source);
  return bounds;
}

nlohmann::json matrix_to_json(const Eigen::MatrixXd& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (Eigen::Index i = 0; i < m.rows(); ++i) rows.push_back(vector_to_json(m.row(i).transpose()));
  return rows;
}

Eigen::MatrixXd matrix_from_json(const nlohmann::json& json, Eigen::Index rows, Eigen::Index cols,
                                 const std::string& what, const std::filesystem::path& source) {
  if (!json.is_array() || static_cast<Eigen::Index>(json.size()) != rows)
    throw Error(what + ": expected " + std::to_string(rows) + " rows", source);
  // Every row's length before the allocation: the matrix is then no larger than the file.
  for (const nlohmann::json& row : json)
    if (!row.is_array() || static_cast<Eigen::Index>(row.size()) != cols)
      throw Error(what + ": expected rows of " + std::to_string(cols) + " numbers", source);
  Eigen::MatrixXd m(rows, cols);
  for (Eigen::Index i = 0; i < rows; ++i)
    m.row(i) = vector_from_json(json[static_cast<std::size_t>(i)], cols, what, source).transpose();
  return m;
}

void write_rows(nlohmann::json& phones, const char* field, const PhoneMatrix& table, const Parents& parents) {
  for (std::size_t p = 0; p < phonetics::kPhoneCount; ++p) {
    if (!is_fitted(parents, static_cast<phonetics::PhoneId>(p))) continue;
    phones[std::string(phonetics::phone_name(static_cast<phonetics::PhoneId>(p)))][field] =
        vector_to_json(table.row(static_cast<Eigen::Index>(p)).transpose());
  }
}

PhoneMatrix read_rows(const nlohmann::json& phones, const char* field, Eigen::Index dim, const Parents& parents,
                      const std::filesystem::path& source, bool positive) {
  PhoneMatrix table = PhoneMatrix::Zero(static_cast<Eigen::Index>(phonetics::kPhoneCount), dim);
  for (std::size_t p = 0; p < phonetics::kPhoneCount; ++p) {
    if (!is_fitted(parents, static_cast<phonetics::PhoneId>(p))) continue;
    const std::string name(phonetics::phone_name(static_cast<phonetics::PhoneId>(p)));
    const auto entry = phones.find(name);
    if (entry == phones.end() || !entry->is_object())
      throw Error("phone " + name + " has no parameters and no backoff", source);
    const auto value = entry->find(field);
    if (value == entry->end()) throw Error("phone " + name + " lacks \"" + field + "\"", source);
    table.row(static_cast<Eigen::Index>(p)) =
        vector_from_json(*value, dim, "phone " + name + " \"" + field + "\"", source, positive).transpose();
  }
  fill_backed_off_rows(table, parents);
  return table;
}

void write_tables(nlohmann::json& phones, std::initializer_list<std::pair<const char*, const PhoneMatrix*>> tables,
                  const Parents& parents) {
  for (const auto& [name, table] : tables) write_rows(phones, name, *table, parents);
}

void read_tables(const nlohmann::json& phones, std::initializer_list<TableField> tables, Eigen::Index dim,
                 const Parents& parents, const std::filesystem::path& source) {
  for (const TableField& field : tables)
    *field.table = read_rows(phones, field.name, dim, parents, source, field.positive);
}

std::string read_choice(const nlohmann::json& json, const char* key, std::initializer_list<const char*> allowed,
                        const std::filesystem::path& source) {
  const auto it = json.find(key);
  const std::string value = it != json.end() && it->is_string() ? it->get<std::string>() : std::string();
  std::string names;
  for (const char* choice : allowed) {
    if (value == choice) return value;
    names += names.empty() ? "" : " or ";
    names += std::string("\"") + choice + "\"";
  }
  throw Error(std::string("\"") + key + "\" must be " + names, source);
}

const nlohmann::json& require_object(const nlohmann::json& json, const char* key, const std::filesystem::path& source) {
  const auto it = json.find(key);
  if (it == json.end() || !it->is_object()) throw Error(std::string("missing object \"") + key + "\"", source);
  return *it;
}

bool read_bool(const nlohmann::json& json, const char* key, const std::filesystem::path& source) {
  const auto it = json.find(key);
  if (it == json.end() || !it->is_boolean()) throw Error(std::string("missing true/false \"") + key + "\"", source);
  return it->get<bool>();
}

}  // namespace lipmotion::dynamics
