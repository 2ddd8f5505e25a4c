#include "dynamics/linear_chain.hpp"

#include <cmath>

#include "core/error.hpp"

namespace lipmotion::dynamics {
namespace {

using ConstRow = Eigen::Map<const Eigen::VectorXd>;
using Row = Eigen::Map<Eigen::VectorXd>;

// One step of the diagonal recursion, written out so that the compiler vectorises it.
inline void diagonal_step(const double* __restrict a, const double* __restrict nu, const double* __restrict prev,
                          double* __restrict next, Eigen::Index d) {
  for (Eigen::Index k = 0; k < d; ++k) next[k] = a[k] * prev[k] + nu[k];
}

class ChainStream final : public FrameStream {
 public:
  explicit ChainStream(const LinearChain& chain) : chain_(chain), state_(chain.dim), scratch_(chain.dim) {}
  void push(phonetics::PhoneId phone) override {
    const double* mu = chain_.mu.row(phone).data();
    if (started_) {
      if (chain_.full()) {
        scratch_.noalias() = chain_.a_full[phone] * state_;
        state_ = scratch_ + chain_.nu.row(phone).transpose();
      } else {
        diagonal_step(chain_.a.row(phone).data(), chain_.nu.row(phone).data(), state_.data(), scratch_.data(),
                      chain_.dim);
        state_.swap(scratch_);
      }
    } else {
      state_ = ConstRow(mu, chain_.dim);
      started_ = true;
    }
    ready_ = true;
  }
  void finish() override {}
  bool pop(double* out) override {
    if (!ready_) return false;
    Row(out, chain_.dim) = state_;
    ready_ = false;
    return true;
  }
  std::size_t latency() const override { return 0; }

 private:
  const LinearChain& chain_;
  Eigen::VectorXd state_, scratch_;
  bool started_ = false;
  bool ready_ = false;
};

}  // namespace

void LinearChain::reset(Eigen::Index d) {
  dim = d;
  const auto rows = static_cast<Eigen::Index>(phonetics::kPhoneCount);
  for (PhoneMatrix* table : {&a, &mu, &nu, &initial_var, &process_var, &first_output_var, &output_var})
    *table = PhoneMatrix::Zero(rows, d);
  a_full.clear();
}

void LinearChain::mean_path(std::span<const phonetics::PhoneId> phones, double* out) const {
  if (phones.empty()) return;
  const Eigen::Index d = dim;
  ConstRow first(mu.row(phones[0]).data(), d);
  Row(out, d) = first;
  for (std::size_t t = 1; t < phones.size(); ++t) {
    const phonetics::PhoneId p = phones[t];
    const double* prev = out + static_cast<Eigen::Index>(t - 1) * d;
    double* next = out + static_cast<Eigen::Index>(t) * d;
    if (full()) {
      Row(next, d).noalias() = a_full[p] * ConstRow(prev, d) + nu.row(p).transpose();
    } else {
      diagonal_step(a.row(p).data(), nu.row(p).data(), prev, next, d);
    }
  }
}

FeatureMatrix LinearChain::mean_trajectory(std::span<const phonetics::PhoneId> phones) const {
  FeatureMatrix out(static_cast<Eigen::Index>(phones.size()), dim);
  mean_path(phones, out.data());
  return out;
}

FeatureMatrix LinearChain::draw(std::span<const phonetics::PhoneId> phones, std::mt19937_64& rng) const {
  const Eigen::Index d = dim;
  FeatureMatrix out(static_cast<Eigen::Index>(phones.size()), d);
  Eigen::VectorXd state(d), noise(d);
  for (std::size_t t = 0; t < phones.size(); ++t) {
    const phonetics::PhoneId p = phones[t];
    standard_normal(rng, noise.data(), d);
    if (t == 0) {
      state = mu.row(p).transpose() + initial_var.row(p).transpose().cwiseSqrt().cwiseProduct(noise);
    } else {
      const Eigen::VectorXd driven =
          full() ? Eigen::VectorXd(a_full[p] * state) : Eigen::VectorXd(a.row(p).transpose().cwiseProduct(state));
      state = driven + nu.row(p).transpose() + process_var.row(p).transpose().cwiseSqrt().cwiseProduct(noise);
    }
    standard_normal(rng, noise.data(), d);
    const PhoneMatrix& output = t == 0 ? first_output_var : output_var;
    out.row(static_cast<Eigen::Index>(t)) =
        (state + output.row(p).transpose().cwiseSqrt().cwiseProduct(noise)).transpose();
  }
  return out;
}

std::unique_ptr<FrameStream> LinearChain::make_stream() const { return std::make_unique<ChainStream>(*this); }

void ChainModel::write_transitions(nlohmann::json& json, nlohmann::json& phones) const {
  json["transition"] = chain_.full() ? "full" : "diagonal";
  if (!chain_.full()) {
    write_rows(phones, "a", chain_.a, parents_);
    return;
  }
  for (std::size_t p = 0; p < phonetics::kPhoneCount; ++p)
    if (is_fitted(parents_, static_cast<phonetics::PhoneId>(p)))
      phones[std::string(phonetics::phone_name(static_cast<phonetics::PhoneId>(p)))]["A"] =
          matrix_to_json(chain_.a_full[p]);
}

void ChainModel::read_transitions(const nlohmann::json& json, const nlohmann::json& phones,
                                  const std::filesystem::path& source) {
  chain_.reset(dim_);
  if (read_choice(json, "transition", {"diagonal", "full"}, source) == "diagonal") {
    chain_.a = read_rows(phones, "a", dim_, parents_, source);
    return;
  }
  chain_.a_full.assign(phonetics::kPhoneCount, Eigen::MatrixXd());
  for (std::size_t p = 0; p < phonetics::kPhoneCount; ++p) {
    if (!is_fitted(parents_, static_cast<phonetics::PhoneId>(p))) continue;
    const std::string name(phonetics::phone_name(static_cast<phonetics::PhoneId>(p)));
    const auto entry = phones.find(name);
    if (entry == phones.end() || !entry->is_object() || !entry->contains("A"))
      throw Error("phone " + name + " lacks \"A\"", source);
    chain_.a_full[p] = matrix_from_json((*entry)["A"], dim_, dim_, "phone " + name + " \"A\"", source);
  }
  for (std::size_t p = 0; p < phonetics::kPhoneCount; ++p) chain_.a_full[p] = chain_.a_full[parents_[p]];
}

}  // namespace lipmotion::dynamics
