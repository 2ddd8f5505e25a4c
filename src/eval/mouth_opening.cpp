#include "eval/mouth_opening.hpp"

#include <optional>

#include "core/error.hpp"
#include "phonetics/phone_classes.hpp"

namespace lipmotion::eval {
namespace {

std::optional<MouthFrame> kind_of(phonetics::PhoneId phone) {
  if (phonetics::is_open_vowel(phone)) return MouthFrame::open_vowel;
  if (phonetics::is_bilabial(phone)) return MouthFrame::bilabial;
  if (phonetics::is_silence(phone) && phone != phonetics::kNoPhone) return MouthFrame::silence;
  return std::nullopt;
}

}  // namespace

std::string_view mouth_frame_name(MouthFrame kind) {
  switch (kind) {
    case MouthFrame::open_vowel:
      return "open_vowels";
    case MouthFrame::bilabial:
      return "bilabials";
    case MouthFrame::silence:
      return "silence";
  }
  return "";
}

MouthOpening mouth_opening(const exports::FaceGeometry& face, std::span<const FeatureMatrix> features,
                           std::span<const std::vector<phonetics::PhoneId>> phones) {
  if (features.size() != phones.size()) throw Error("mouth opening: as many phone sequences as tracks are needed");
  std::array<double, 3> sum{};
  MouthOpening result;
  Eigen::VectorXd combined;
  for (std::size_t s = 0; s < features.size(); ++s) {
    if (static_cast<std::size_t>(features[s].rows()) != phones[s].size())
      throw Error("mouth opening: a track's frames and phones differ in number");
    for (Eigen::Index t = 0; t < features[s].rows(); ++t) {
      const std::optional<MouthFrame> kind = kind_of(phones[s][static_cast<std::size_t>(t)]);
      if (!kind) continue;
      combined = features[s].row(t).transpose();
      const auto k = static_cast<std::size_t>(*kind);
      sum[k] += face.measures(combined).opening;
      ++result.frames[k];
    }
  }
  for (std::size_t k = 0; k < sum.size(); ++k)
    if (result.frames[k] > 0) result.mean[k] = sum[k] / static_cast<double>(result.frames[k]);
  return result;
}

}  // namespace lipmotion::eval
