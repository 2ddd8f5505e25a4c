#include "dynamics/hmm.hpp"

namespace lipmotion::dynamics {
namespace {

class MeanStream final : public FrameStream {
 public:
  explicit MeanStream(const PhoneMatrix& mean) : mean_(mean) {}
  void push(phonetics::PhoneId phone) override {
    phone_ = phone;
    ready_ = true;
  }
  void finish() override {}
  bool pop(double* out) override {
    if (!ready_) return false;
    Eigen::Map<Eigen::RowVectorXd>(out, mean_.cols()) = mean_.row(phone_);
    ready_ = false;
    return true;
  }
  std::size_t latency() const override { return 0; }

 private:
  const PhoneMatrix& mean_;
  phonetics::PhoneId phone_ = 0;
  bool ready_ = false;
};

}  // namespace

void HmmModel::fit_parameters(std::span<const track::Track> tracks, const FitOptions& options) {
  PhoneMoments moments(dim_);
  for (const track::Track& track : tracks)
    for (std::size_t t = 0; t < track.frames(); ++t)
      moments.add(track.phones[t], track.features.row(static_cast<Eigen::Index>(t)));
  moments.estimate(parents_, variance_floor(tracks, options.variance_floor), mean_, variance_);
}

double HmmModel::log_likelihood(const track::Track& track) const {
  check_track(track);
  const std::vector<phonetics::PhoneId> phones = resolve(track.phones);
  double total = 0.0;
  for (std::size_t t = 0; t < phones.size(); ++t)
    total += log_normal_diagonal(track.features.row(static_cast<Eigen::Index>(t)), mean_.row(phones[t]),
                                 variance_.row(phones[t]));
  return total / static_cast<double>(phones.size());
}

FeatureMatrix HmmModel::mean_trajectory(std::span<const phonetics::PhoneId> phones) const {
  FeatureMatrix out(static_cast<Eigen::Index>(phones.size()), dim_);
  for (std::size_t t = 0; t < phones.size(); ++t) out.row(static_cast<Eigen::Index>(t)) = mean_.row(phones[t]);
  return out;
}

FeatureMatrix HmmModel::draw(std::span<const phonetics::PhoneId> phones, std::mt19937_64& rng) const {
  FeatureMatrix out = mean_trajectory(phones);
  Eigen::RowVectorXd noise(dim_);
  for (std::size_t t = 0; t < phones.size(); ++t) {
    standard_normal(rng, noise.data(), dim_);
    out.row(static_cast<Eigen::Index>(t)) += variance_.row(phones[t]).cwiseSqrt().cwiseProduct(noise);
  }
  return out;
}

std::unique_ptr<FrameStream> HmmModel::make_stream() const { return std::make_unique<MeanStream>(mean_); }

void HmmModel::write_parameters(nlohmann::json& json) const {
  nlohmann::json phones = nlohmann::json::object();
  write_rows(phones, "mean", mean_, parents_);
  write_rows(phones, "variance", variance_, parents_);
  json["phones"] = phones;
}

void HmmModel::read_parameters(const nlohmann::json& json, const std::filesystem::path& source) {
  const nlohmann::json& phones = require_object(json, "phones", source);
  mean_ = read_rows(phones, "mean", dim_, parents_, source);
  variance_ = read_rows(phones, "variance", dim_, parents_, source, true);
}

}  // namespace lipmotion::dynamics
