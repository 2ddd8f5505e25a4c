#include "serve/face_pack.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/error.hpp"

namespace lipmotion::serve {
namespace {

// Arrays appended to the data, each at a 4-byte aligned offset that the header records.
class PackData {
 public:
  template <typename T>
  void add(nlohmann::json& header, const char* name, const std::vector<T>& values) {
    while (bytes_.size() % 4 != 0) bytes_ += '\0';
    header[name] = {{"offset", bytes_.size()}, {"count", values.size()}};
    bytes_.append(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(T));
  }
  const std::string& bytes() const { return bytes_; }

 private:
  std::string bytes_;
};

// The mesh in the picture: pose(mean + shape_modes * combined_shape_basis * c) = mean_points +
// shape_basis * c, the pose being a similarity (linear in its points plus a shift).
void add_shape(const face::AamModel& model, nlohmann::json& header, PackData& data) {
  const face::Similarity& pose = model.mean_frame_pose;
  const Eigen::MatrixXd modes = model.shape_modes * model.combined_shape_basis();  // 2N x nc
  const int points = model.point_total();
  std::vector<float> mean(2 * static_cast<std::size_t>(points));
  const face::Points placed = pose.apply(face::points_from_vector(model.mean_shape));
  for (int k = 0; k < points; ++k) {
    mean[2 * k] = static_cast<float>(placed(k, 0));
    mean[2 * k + 1] = static_cast<float>(placed(k, 1));
  }
  std::vector<float> basis;
  basis.reserve(static_cast<std::size_t>(modes.size()));
  for (Eigen::Index column = 0; column < modes.cols(); ++column)
    for (int k = 0; k < points; ++k) {
      const double x = modes(2 * k, column), y = modes(2 * k + 1, column);
      basis.push_back(static_cast<float>(pose.a * x - pose.b * y));
      basis.push_back(static_cast<float>(pose.b * x + pose.a * y));
    }
  data.add(header, "mean_points", mean);
  data.add(header, "shape_basis", basis);
}

// raw = gain * (mean + basis * c) + bias, the gain and bias the model's typical lighting.
void add_texture(const face::AamModel& model, nlohmann::json& header, PackData& data) {
  const auto gain = static_cast<float>(model.mean_gain), bias = static_cast<float>(model.mean_bias);
  std::vector<float> mean(static_cast<std::size_t>(model.texture_size()));
  for (std::size_t k = 0; k < mean.size(); ++k)
    mean[k] = gain * model.texture_mean[static_cast<Eigen::Index>(k)] + bias;
  const face::TextureModes& modes = model.combined_texture_basis();
  std::vector<std::int16_t> basis;
  basis.reserve(static_cast<std::size_t>(modes.size()));
  nlohmann::json scales = nlohmann::json::array();
  for (Eigen::Index column = 0; column < modes.cols(); ++column) {
    const float largest =
        std::max(modes.col(column).cwiseAbs().maxCoeff() * std::abs(gain), std::numeric_limits<float>::min());
    const float scale = largest / 32767.0f;
    scales.push_back(scale);
    for (Eigen::Index row = 0; row < modes.rows(); ++row)
      basis.push_back(static_cast<std::int16_t>(std::lround(gain * modes(row, column) / scale)));
  }
  std::vector<std::uint16_t> pixels;
  const face::PiecewiseAffineWarp& warp = model.warp();
  for (int k = 0; k < warp.pixel_count(); ++k) {
    pixels.push_back(static_cast<std::uint16_t>(warp.pixel_x(k)));
    pixels.push_back(static_cast<std::uint16_t>(warp.pixel_y(k)));
  }
  header["texture_scales"] = scales;
  data.add(header, "texture_mean", mean);
  data.add(header, "texture_basis", basis);
  data.add(header, "pixels", pixels);
}

void add_mesh_and_picture(const face::AamModel& model, nlohmann::json& header, PackData& data) {
  const face::PiecewiseAffineWarp& warp = model.warp();
  nlohmann::json reference = nlohmann::json::array();
  for (Eigen::Index k = 0; k < warp.reference().rows(); ++k)
    reference.push_back({warp.reference()(k, 0), warp.reference()(k, 1)});
  header["reference_points"] = reference;
  header["triangles"] = warp.triangles();
  header["reference_width"] = warp.width();
  header["reference_height"] = warp.height();
  header["picture_width"] = model.mean_frame.width;
  header["picture_height"] = model.mean_frame.height;
  data.add(header, "picture", model.mean_frame.pixels);
}

template <typename T>
std::vector<T> array_of(const nlohmann::json& header, const std::string& data, const char* name) {
  const auto offset = header.at(name).at("offset").get<std::size_t>(),
             count = header.at(name).at("count").get<std::size_t>();
  if (offset + count * sizeof(T) > data.size())
    throw Error(std::string("the face pack's ") + name + " runs past its end");
  std::vector<T> values(count);
  std::memcpy(values.data(), data.data() + offset, count * sizeof(T));
  return values;
}

}  // namespace

std::string make_face_pack(const face::AamModel& model) {
  nlohmann::json header;
  header["format"] = "lipmotion-face-pack";
  header["version"] = 1;
  header["parameters"] = model.parameter_count();
  header["points"] = model.point_total();
  header["texture_pixels"] = model.warp().pixel_count();
  header["face_model_id"] = model.id();
  // The inner lips' middle points (iBUG 62 and 66): how far the mouth is open.
  header["inner_lips"] =
      model.scheme == face::PointScheme::paper23 ? std::vector<int>{12, 13} : std::vector<int>{62, 66};
  PackData data;
  add_shape(model, header, data);
  add_texture(model, header, data);
  add_mesh_and_picture(model, header, data);
  std::string text = header.dump();
  while (text.size() % 4 != 0) text += ' ';
  std::string pack(kFacePackMagic, sizeof kFacePackMagic);
  const auto length = static_cast<std::uint32_t>(text.size());
  for (int shift = 0; shift < 32; shift += 8) pack += static_cast<char>((length >> shift) & 0xff);
  return pack + text + data.bytes();
}

DecodedFace decode_face_pack(const std::string& pack, const Eigen::VectorXd& combined) {
  if (pack.size() < 12 || std::memcmp(pack.data(), kFacePackMagic, sizeof kFacePackMagic) != 0)
    throw Error("not a face pack");
  std::uint32_t length = 0;
  for (int k = 0; k < 4; ++k) length |= std::uint32_t(std::uint8_t(pack[8 + k])) << (8 * k);
  if (12 + std::size_t(length) > pack.size()) throw Error("the face pack's header runs past its end");
  const nlohmann::json header = nlohmann::json::parse(pack.substr(12, length));
  const std::string data = pack.substr(12 + length);
  const auto parameters = header.at("parameters").get<Eigen::Index>();
  if (combined.size() != parameters) throw Error("the parameters do not match the face pack");
  DecodedFace face;
  const std::vector<float> mean_points = array_of<float>(header, data, "mean_points");
  const std::vector<float> shape_basis = array_of<float>(header, data, "shape_basis");
  face.points.assign(mean_points.begin(), mean_points.end());
  for (Eigen::Index j = 0; j < parameters; ++j)
    for (std::size_t k = 0; k < face.points.size(); ++k)
      face.points[k] += shape_basis[std::size_t(j) * face.points.size() + k] * combined[j];
  face.texture = array_of<float>(header, data, "texture_mean");
  const std::vector<std::int16_t> texture_basis = array_of<std::int16_t>(header, data, "texture_basis");
  for (Eigen::Index j = 0; j < parameters; ++j) {
    const double step = header.at("texture_scales").at(static_cast<std::size_t>(j)).get<double>() * combined[j];
    for (std::size_t k = 0; k < face.texture.size(); ++k)
      face.texture[k] += static_cast<float>(texture_basis[std::size_t(j) * face.texture.size() + k] * step);
  }
  return face;
}

}  // namespace lipmotion::serve
