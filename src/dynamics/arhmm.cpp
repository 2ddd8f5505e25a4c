#include "dynamics/arhmm.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "core/error.hpp"
#include "core/log.hpp"
#include "dynamics/dpds.hpp"
#include "dynamics/regression.hpp"

namespace lipmotion::dynamics {

void ArHmmModel::fit_parameters(std::span<const track::Track> tracks, const FitOptions& options) {
  const Eigen::VectorXd floor = variance_floor(tracks, options.variance_floor);
  chain_.reset(dim_);
  // First frames: a diagonal Gaussian per phone, pooled with the phone's other frames when it
  // starts few tracks.
  PhoneMoments first(dim_), all(dim_);
  for (const track::Track& track : tracks) {
    first.add(track.phones.front(), track.features.row(0));
    for (std::size_t t = 0; t < track.frames(); ++t)
      all.add(track.phones[t], track.features.row(static_cast<Eigen::Index>(t)));
  }
  pooled_first_frames(first, all, parents_, options.min_first_frames, floor, chain_.mu, chain_.initial_var);
  if (options.full_transition) {
    fit_full_transitions(tracks, floor);
  } else {
    TransitionMoments(tracks, dim_).regress(kMaxTransition, floor, chain_.a, chain_.nu, chain_.process_var);
  }
  for (PhoneMatrix* table : {&chain_.a, &chain_.nu, &chain_.process_var, &chain_.mu, &chain_.initial_var})
    fill_backed_off_rows(*table, parents_);
  if (chain_.full())
    for (std::size_t p = 0; p < phonetics::kPhoneCount; ++p) chain_.a_full[p] = chain_.a_full[parents_[p]];
}

// Per phone, y_t ~ A y_{t-1} + nu by least squares on [y_{t-1}, 1], with Q the diagonal of the
// residual covariance.
void ArHmmModel::fit_full_transitions(std::span<const track::Track> tracks, const Eigen::VectorXd& floor) {
  const Eigen::Index d = dim_;
  std::vector<Eigen::MatrixXd> gram(phonetics::kPhoneCount, Eigen::MatrixXd::Zero(d + 1, d + 1));
  std::vector<Eigen::MatrixXd> cross(phonetics::kPhoneCount, Eigen::MatrixXd::Zero(d + 1, d));
  std::vector<Eigen::MatrixXd> outer(phonetics::kPhoneCount, Eigen::MatrixXd::Zero(d, d));
  std::array<double, phonetics::kPhoneCount> count{};
  Eigen::VectorXd regressor(d + 1);
  for (const track::Track& track : tracks) {
    for (Eigen::Index t = 1; t < track.features.rows(); ++t) {
      const phonetics::PhoneId p = track.phones[static_cast<std::size_t>(t)];
      regressor << track.features.row(t - 1).transpose(), 1.0;
      gram[p].selfadjointView<Eigen::Lower>().rankUpdate(regressor);
      cross[p].noalias() += regressor * track.features.row(t);
      outer[p].noalias() += track.features.row(t).transpose() * track.features.row(t);
      count[p] += 1.0;
    }
  }
  chain_.a_full.assign(phonetics::kPhoneCount, Eigen::MatrixXd::Zero(d, d));
  chain_.process_var = floor.transpose().replicate(static_cast<Eigen::Index>(phonetics::kPhoneCount), 1);
  for (std::size_t p = 0; p < phonetics::kPhoneCount; ++p) {
    if (!is_fitted(parents_, static_cast<phonetics::PhoneId>(p)) || count[p] == 0.0) continue;
    Eigen::MatrixXd g = gram[p].selfadjointView<Eigen::Lower>();
    // A small ridge: with fewer transitions than d + 1 the regression is underdetermined.
    g.diagonal().array() += 1e-9 * g.diagonal().maxCoeff();
    const Eigen::MatrixXd coefficients = g.ldlt().solve(cross[p]);  // (d + 1) x d
    chain_.a_full[p] = coefficients.topRows(d).transpose();
    chain_.nu.row(static_cast<Eigen::Index>(p)) = coefficients.row(d);
    // Residual sum of squares: sum y y^T - C^T G C (at the least-squares C).
    const Eigen::MatrixXd residual = outer[p] - coefficients.transpose() * g * coefficients;
    chain_.process_var.row(static_cast<Eigen::Index>(p)) = (residual.diagonal() / count[p]).cwiseMax(floor).transpose();
    const double radius = chain_.a_full[p].eigenvalues().cwiseAbs().maxCoeff();
    if (radius >= 1.0)
      warn("arhmm: the fitted transition of phone {} is unstable (spectral radius {:.3f}): its mean path grows",
           phonetics::phone_name(static_cast<phonetics::PhoneId>(p)), radius);
  }
}

double ArHmmModel::log_likelihood(const track::Track& track) const {
  check_track(track);
  const std::vector<phonetics::PhoneId> phones = resolve(track.phones);
  double total =
      log_normal_diagonal(track.features.row(0), chain_.mu.row(phones[0]), chain_.initial_var.row(phones[0]));
  Eigen::RowVectorXd predicted(dim_);
  for (std::size_t t = 1; t < phones.size(); ++t) {
    const auto row = static_cast<Eigen::Index>(t);
    const phonetics::PhoneId p = phones[t];
    if (chain_.full())
      predicted = (chain_.a_full[p] * track.features.row(row - 1).transpose()).transpose() + chain_.nu.row(p);
    else
      predicted = chain_.a.row(p).cwiseProduct(track.features.row(row - 1)) + chain_.nu.row(p);
    total += log_normal_diagonal(track.features.row(row), predicted, chain_.process_var.row(p));
  }
  return total / static_cast<double>(phones.size());
}

void ArHmmModel::write_parameters(nlohmann::json& json) const {
  nlohmann::json phones = nlohmann::json::object();
  write_transitions(json, phones);
  write_tables(phones,
               {{"nu", &chain_.nu},
                {"process_variance", &chain_.process_var},
                {"mu", &chain_.mu},
                {"first_variance", &chain_.initial_var}},
               parents_);
  json["phones"] = phones;
}

void ArHmmModel::read_parameters(const nlohmann::json& json, const std::filesystem::path& source) {
  const nlohmann::json& phones = require_object(json, "phones", source);
  read_transitions(json, phones, source);
  read_tables(phones,
              {{"nu", &chain_.nu},
               {"process_variance", &chain_.process_var, true},
               {"mu", &chain_.mu},
               {"first_variance", &chain_.initial_var, true}},
              dim_, parents_, source);
}

}  // namespace lipmotion::dynamics
