#include "face/aam_model.hpp"

#include <cmath>
#include <cstring>

#include <fmt/format.h>

#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/limits.hpp"
#include "core/text.hpp"

namespace lipmotion::face {

std::pair<double, double> normalise_texture(float* texture, int size) {
  double sum = 0, sum_sq = 0;
  for (int i = 0; i < size; ++i) {
    sum += texture[i];
    sum_sq += double(texture[i]) * texture[i];
  }
  const double mean = sum / size;
  const double gain = std::sqrt(std::max(sum_sq / size - mean * mean, 1e-6));
  const float scale = float(1.0 / gain), shift = float(mean);
  for (int i = 0; i < size; ++i) texture[i] = (texture[i] - shift) * scale;
  return {gain, mean};
}

void AamModel::finish() {
  const Points reference = reference_pose.apply(points_from_vector(mean_shape));
  warp_ = PiecewiseAffineWarp(reference, triangles);
  if (texture_mean.size() != texture_size())
    throw Error(
        fmt::format("the texture has {} values but the reference frame {}", texture_mean.size(), texture_size()));
  const Eigen::Index ns = shape_mode_count();
  combined_shape_basis_ = combined_modes.topRows(ns) / shape_weight;
  combined_texture_basis_ =
      (texture_modes.cast<double>() * combined_modes.bottomRows(texture_mode_count())).cast<float>();
}

Points AamModel::normalised_points(const Eigen::VectorXd& shape_params) const {
  return points_from_vector(mean_shape + shape_modes * shape_params);
}

Points AamModel::image_points(const Eigen::VectorXd& shape_params, const Similarity& pose) const {
  return pose.apply(normalised_points(shape_params));
}

std::pair<Similarity, Eigen::VectorXd> AamModel::explain_points(const Points& image_points) const {
  const Points mean = points_from_vector(mean_shape);
  const Similarity pose = fit_similarity(mean, image_points);
  const Points local = pose.inverse().apply(image_points);
  Eigen::VectorXd params = shape_modes.transpose() * (as_vector(local) - mean_shape);
  return {pose, params};
}

Eigen::VectorXd AamModel::shape_params_of(const Eigen::VectorXd& combined) const {
  return combined_shape_basis_ * combined;
}

void AamModel::texture_of(const Eigen::VectorXd& combined, float* normalised_texture) const {
  Eigen::Map<TextureVector> out(normalised_texture, texture_size());
  out = texture_mean + combined_texture_basis_ * combined.cast<float>();
}

Eigen::VectorXd AamModel::combined_of(const Eigen::VectorXd& shape_params,
                                      const Eigen::VectorXd& texture_params) const {
  const Eigen::Index ns = shape_mode_count();
  return combined_modes.topRows(ns).transpose() * (shape_weight * shape_params) +
         combined_modes.bottomRows(texture_mode_count()).transpose() * texture_params;
}

// ---- the file ----
// Layout (little-endian): magic, version, then the sizes, then the arrays (float64 for the shape
// and combined models, float32 for the large texture arrays), then an FNV-1a 64 checksum of every
// byte before it. Every size is checked against the rest before anything is allocated.

namespace {

constexpr char kMagic[8] = {'L', 'M', 'A', 'A', 'M', '\r', '\n', '\x1a'};
constexpr std::uint32_t kVersion = 1;

std::string model_id(std::uint64_t checksum) { return fmt::format("fnv1a64:{:016x}", checksum); }

std::uint64_t fnv1a(const char* data, std::size_t size) {
  std::uint64_t hash = 1469598103934665603ull;
  for (std::size_t i = 0; i < size; ++i) hash = (hash ^ std::uint8_t(data[i])) * 1099511628211ull;
  return hash;
}

class Writer {
 public:
  template <typename T>
  void put(T value) {
    bytes_.append(reinterpret_cast<const char*>(&value), sizeof(T));
  }
  template <typename T>
  void put_array(const T* data, std::size_t count) {
    bytes_.append(reinterpret_cast<const char*>(data), count * sizeof(T));
  }
  void put_similarity(const Similarity& s) {
    put(s.a);
    put(s.b);
    put(s.tx);
    put(s.ty);
  }
  std::string& bytes() { return bytes_; }

 private:
  std::string bytes_;
};

class Reader {
 public:
  Reader(const std::string& bytes, const std::filesystem::path& path) : bytes_(bytes), path_(path) {}
  template <typename T>
  T get() {
    T value;
    need(sizeof(T));
    std::memcpy(&value, bytes_.data() + at_, sizeof(T));
    at_ += sizeof(T);
    return value;
  }
  template <typename T>
  void get_array(T* data, std::size_t count) {
    need(count * sizeof(T));
    std::memcpy(data, bytes_.data() + at_, count * sizeof(T));
    at_ += count * sizeof(T);
  }
  Similarity get_similarity() {
    Similarity s;
    s.a = get<double>();
    s.b = get<double>();
    s.tx = get<double>();
    s.ty = get<double>();
    return s;
  }
  std::uint32_t get_size(std::uint32_t limit, const char* what) {
    const auto n = get<std::uint32_t>();
    if (n > limit) throw Error(fmt::format("corrupt face model ({} = {} is out of range)", what, n), path_);
    return n;
  }
  std::size_t position() const { return at_; }

 private:
  void need(std::size_t n) const {
    if (n > bytes_.size() - at_) throw Error("truncated face model", path_);
  }
  const std::string& bytes_;
  const std::filesystem::path& path_;
  std::size_t at_ = 0;
};

// Error naming `path` unless every value of `m` is finite and in the range the model's
// construction gives it (before the warp is built from the mean shape).
void check_values(const AamModel& m, const std::filesystem::path& path) {
  const auto fail = [&](const char* what) { throw Error(std::string("corrupt face model (") + what + ")", path); };
  const auto finite_pose = [](const Similarity& s) {
    return std::isfinite(s.a) && std::isfinite(s.b) && std::isfinite(s.tx) && std::isfinite(s.ty) && s.scale() > 0;
  };
  if (!(std::isfinite(m.shape_weight) && m.shape_weight > 0) || !(std::isfinite(m.mean_gain) && m.mean_gain > 0) ||
      !std::isfinite(m.mean_bias) || !finite_pose(m.reference_pose) || !finite_pose(m.mean_frame_pose))
    fail("a scale or a pose that is not a positive finite number");
  if (!std::isfinite(m.retained.shape) || !std::isfinite(m.retained.texture) || !std::isfinite(m.retained.combined))
    fail("a retained variance that is not finite");
  // The mean shape has unit norm and the modes are orthonormal, so no entry exceeds 1 (with a margin
  // for the float texture modes' rounding).
  constexpr double kUnit = 1.0 + 1e-3;
  const auto unit_bounded = [&](const auto& x) { return x.allFinite() && (x.array().abs() <= kUnit).all(); };
  if (!unit_bounded(m.mean_shape)) fail("the mean shape is not a normalised shape");
  if (!unit_bounded(m.shape_modes) || !unit_bounded(m.texture_modes) || !unit_bounded(m.combined_modes))
    fail("a mode that is not a unit vector");
  const auto positive = [](const Eigen::VectorXd& v) { return v.allFinite() && (v.array() > 0).all(); };
  if (!positive(m.shape_variances) || !positive(m.texture_variances) || !positive(m.combined_variances))
    fail("a variance that is not a positive finite number");
  if (!m.texture_mean.allFinite()) fail("a texture value that is not finite");
}

}  // namespace

void AamModel::save(const std::filesystem::path& path) const {
  Writer w;
  w.put_array(kMagic, sizeof kMagic);
  w.put(kVersion);
  w.put(std::uint32_t(point_total()));
  w.put(std::uint32_t(shape_mode_count()));
  w.put(std::uint32_t(texture_mode_count()));
  w.put(std::uint32_t(parameter_count()));
  w.put(std::uint32_t(triangles.size()));
  w.put(std::uint32_t(texture_size()));
  w.put(std::uint32_t(mean_frame.width));
  w.put(std::uint32_t(mean_frame.height));
  w.put_similarity(reference_pose);
  w.put_similarity(mean_frame_pose);
  w.put(shape_weight);
  w.put(mean_gain);
  w.put(mean_bias);
  w.put(retained.shape);
  w.put(retained.texture);
  w.put(retained.combined);
  w.put_array(mean_shape.data(), mean_shape.size());
  w.put_array(shape_modes.data(), shape_modes.size());
  w.put_array(shape_variances.data(), shape_variances.size());
  for (const auto& t : triangles) w.put_array(t.data(), 3);
  w.put_array(texture_mean.data(), texture_mean.size());
  w.put_array(texture_modes.data(), texture_modes.size());
  w.put_array(texture_variances.data(), texture_variances.size());
  w.put_array(combined_modes.data(), combined_modes.size());
  w.put_array(combined_variances.data(), combined_variances.size());
  w.put_array(mean_frame.pixels.data(), mean_frame.pixels.size());
  w.put(fnv1a(w.bytes().data(), w.bytes().size()));
  write_atomically(
      path, [&](std::ostream& out) { out.write(w.bytes().data(), std::streamsize(w.bytes().size())); }, true);
}

AamModel AamModel::load(const std::filesystem::path& path) {
  // Whatever escapes (an allocation failure) still names the file.
  return reading(path, [&]() {
    const std::string bytes = read_file(path);
    if (bytes.size() < sizeof kMagic + 8 || std::memcmp(bytes.data(), kMagic, sizeof kMagic) != 0)
      throw Error("not a lipmotion face model (.aam)", path);
    std::uint64_t stored = 0;
    std::memcpy(&stored, bytes.data() + bytes.size() - 8, 8);
    if (fnv1a(bytes.data(), bytes.size() - 8) != stored) throw Error("corrupt face model (checksum mismatch)", path);
    Reader r(bytes, path);
    char magic[8];
    r.get_array(magic, 8);
    const auto version = r.get<std::uint32_t>();
    if (version != kVersion)
      throw Error(
          fmt::format("face model version {} is not supported (this program reads version {})", version, kVersion),
          path);
    AamModel m;
    try {
      const auto points = r.get_size(kIbugPointCount, "point count");
      m.scheme = scheme_for_point_count(int(points));
      const auto ns = r.get_size(2 * points, "shape modes");
      const auto nt = r.get_size(4096, "texture modes");
      const auto nc = r.get_size(ns + nt, "combined parameters");
      const auto nt_triangles = r.get_size(4 * points, "triangles");
      const auto texture_size = r.get_size(1u << 26, "texture size");
      const auto frame_width = r.get_size(1u << 14, "frame width");
      const auto frame_height = r.get_size(1u << 14, "frame height");
      const std::size_t expected = std::size_t(8) * (2 * points + 2 * points * ns + ns + (ns + nt) * nc + nc + nt) +
                                   std::size_t(4) * (3 * nt_triangles + texture_size * (1 + std::size_t(nt))) +
                                   std::size_t(3) * frame_width * frame_height + 8 * 14 + 8;
      if (bytes.size() - r.position() != expected)
        throw Error("corrupt face model (sizes do not match its length)", path);
      m.reference_pose = r.get_similarity();
      m.mean_frame_pose = r.get_similarity();
      m.shape_weight = r.get<double>();
      m.mean_gain = r.get<double>();
      m.mean_bias = r.get<double>();
      m.retained.shape = r.get<double>();
      m.retained.texture = r.get<double>();
      m.retained.combined = r.get<double>();
      m.mean_shape.resize(2 * points);
      r.get_array(m.mean_shape.data(), m.mean_shape.size());
      m.shape_modes.resize(2 * points, ns);
      r.get_array(m.shape_modes.data(), m.shape_modes.size());
      m.shape_variances.resize(ns);
      r.get_array(m.shape_variances.data(), ns);
      m.triangles.resize(nt_triangles);
      for (auto& t : m.triangles) {
        r.get_array(t.data(), 3);
        for (int v : t)
          if (v < 0 || v >= int(points)) throw Error("corrupt face model (triangle vertex out of range)", path);
      }
      m.texture_mean.resize(texture_size);
      r.get_array(m.texture_mean.data(), texture_size);
      m.texture_modes.resize(texture_size, nt);
      r.get_array(m.texture_modes.data(), m.texture_modes.size());
      m.texture_variances.resize(nt);
      r.get_array(m.texture_variances.data(), nt);
      m.combined_modes.resize(ns + nt, nc);
      r.get_array(m.combined_modes.data(), m.combined_modes.size());
      m.combined_variances.resize(nc);
      r.get_array(m.combined_variances.data(), nc);
      m.mean_frame = RgbImage(int(frame_width), int(frame_height));
      r.get_array(m.mean_frame.pixels.data(), m.mean_frame.pixels.size());
      check_values(m, path);
      m.finish();
      m.id_ = model_id(stored);
    } catch (const Error& e) {
      if (!e.file().empty()) throw;
      throw Error(std::string("corrupt face model (") + e.what() + ")", path);
    }
    return m;
  });
}

void check_made_for(const track::Track& track, const AamModel& model, const std::filesystem::path& model_file,
                    const std::filesystem::path& track_file) {
  const std::string* id = track.find_metadata("face_model_id");
  if (id != nullptr && !model.id().empty() && *id != model.id())
    throw Error(
        fmt::format("was made for another face model ({}) than {} ({}): give the face model of the same speaker", *id,
                    model_file.filename().string(), model.id()),
        track_file);
}

}  // namespace lipmotion::face
