#include "align/acoustic_model.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <numbers>
#include <string_view>

#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/limits.hpp"
#include "core/text.hpp"

namespace lipmotion::align {
namespace {

static_assert(std::endian::native == std::endian::little, "the model file is little-endian");

// File layout (all little-endian): magic, u32 version, then the sections in the order written by
// save(), then a u64 FNV-1a checksum of every byte before it.
constexpr std::string_view kMagic = "LIPMOTION-ALIGNER\n";
// Version 2 added the word HMMs (a section after the pronunciations), version 3 the boundary
// corrections (after the word HMMs), version 4 the posterior boundary scale, version 5 the local
// mismatch statistics, version 6 the word pairs' boundary corrections, version 7 the wrong
// transcripts' local mismatch statistics (last); older files still load, with Viterbi boundaries
// (scale 0), as their corrections were learnt on them, without the local mismatch check, with
// phone pair corrections only and with a local check from the right transcripts alone.
constexpr std::uint32_t kVersion = 7;
constexpr std::uint32_t kOldestVersion = 1;
// Bounds that no real model comes near; they keep a corrupt count from allocating gigabytes.
constexpr std::uint32_t kMaxDim = 1024;
constexpr std::uint32_t kMaxStates = 4096;
constexpr std::uint32_t kMaxComponents = 1024;
constexpr std::uint32_t kMaxHmmStates = 16;
constexpr std::uint32_t kMaxConfigBytes = 1 << 16;
constexpr std::uint32_t kMaxWords = 1 << 22;
constexpr std::uint32_t kMaxVariants = 1024;
constexpr std::uint32_t kMaxPhonesPerWord = 256;
// Graph transitions store HMM indices as int16 and HTK state numbers as int8.
constexpr std::uint32_t kMaxWordHmms = 16384;
constexpr std::uint32_t kMaxWordHmmStates = 120;
constexpr std::uint32_t kMaxStatesPerPhone = 8;

std::uint64_t fnv1a(const char* data, std::size_t size) {
  std::uint64_t hash = 1469598103934665603ULL;
  for (std::size_t i = 0; i < size; ++i) {
    hash ^= static_cast<unsigned char>(data[i]);
    hash *= 1099511628211ULL;
  }
  return hash;
}

class Writer {
 public:
  template <typename T>
  void put(T value) {
    const auto* p = reinterpret_cast<const char*>(&value);
    bytes_.append(p, sizeof(T));
  }
  void put_doubles(const double* values, std::size_t count) {
    bytes_.append(reinterpret_cast<const char*>(values), count * sizeof(double));
  }
  void put_string(const std::string& s) {
    put<std::uint32_t>(static_cast<std::uint32_t>(s.size()));
    bytes_.append(s);
  }
  std::string finish() {
    const std::uint64_t sum = fnv1a(bytes_.data(), bytes_.size());
    put(sum);
    return std::move(bytes_);
  }
  std::string bytes_;
};

class Reader {
 public:
  Reader(std::string_view bytes, const std::filesystem::path& file) : bytes_(bytes), file_(file) {}
  template <typename T>
  T get() {
    T value;
    std::memcpy(&value, take(sizeof(T)), sizeof(T));
    return value;
  }
  std::uint32_t get_count(std::uint32_t limit, const char* what) {
    const auto n = get<std::uint32_t>();
    if (n > limit)
      throw Error(std::string("not a valid aligner model (implausible ") + what + " " + std::to_string(n) + ")", file_);
    return n;
  }
  void get_doubles(double* out, std::size_t count) {
    if (count == 0) return;  // `out` may be an empty matrix's null data, which memcpy must not get
    std::memcpy(out, take(count * sizeof(double)), count * sizeof(double));
  }
  std::string get_string(std::uint32_t limit) {
    const auto n = get_count(limit, "text length");
    return std::string(take(n), n);
  }
  bool at_end() const { return position_ == bytes_.size(); }

 private:
  const char* take(std::size_t n) {
    if (bytes_.size() - position_ < n) throw Error("aligner model is truncated", file_);
    const char* p = bytes_.data() + position_;
    position_ += n;
    return p;
  }
  std::string_view bytes_;
  std::size_t position_ = 0;
  const std::filesystem::path& file_;
};

bool all_finite(const auto& m) { return m.allFinite(); }

constexpr double kLogZeroValue = -std::numeric_limits<double>::infinity();

}  // namespace

ScoreStatistics ScoreStatistics::of(const std::vector<double>& values) {
  ScoreStatistics stats;
  if (values.empty()) return stats;
  stats.count = values.size();
  stats.minimum = stats.maximum = values.front();
  for (double v : values) {
    stats.mean += v;
    stats.minimum = std::min(stats.minimum, v);
    stats.maximum = std::max(stats.maximum, v);
  }
  stats.mean /= static_cast<double>(values.size());
  double square_sum = 0.0;
  for (double v : values) square_sum += (v - stats.mean) * (v - stats.mean);
  stats.stddev = values.size() > 1 ? std::sqrt(square_sum / static_cast<double>(values.size() - 1)) : 0.0;
  return stats;
}

double DiagonalGmm::log_likelihood(const Eigen::Ref<const Eigen::VectorXd>& x) const {
  const double log_two_pi = std::log(2.0 * std::numbers::pi);
  double total = kLogZeroValue;
  for (Eigen::Index k = 0; k < components(); ++k) {
    double exponent = static_cast<double>(dim()) * log_two_pi;
    for (Eigen::Index d = 0; d < dim(); ++d) {
      const double diff = x[d] - means(k, d);
      exponent += std::log(variances(k, d)) + diff * diff / variances(k, d);
    }
    const double term = std::log(weights[k]) - 0.5 * exponent;
    const double top = std::max(total, term);
    total = top + std::log(std::exp(total - top) + std::exp(term - top));
  }
  return total;
}

AcousticModel AcousticModel::prototype(const Eigen::VectorXd& mean, const Eigen::VectorXd& variance,
                                       const Eigen::VectorXd& variance_floor, const Topology& topology) {
  AcousticModel model;
  model.variance_floor = variance_floor;
  DiagonalGmm flat;
  flat.weights = Eigen::VectorXd::Ones(1);
  flat.means = mean.transpose();
  flat.variances = variance.cwiseMax(variance_floor).transpose();
  for (std::size_t p = 0; p < phonetics::kPhoneCount; ++p) {
    PhoneHmm& hmm = model.hmms[p];
    const int S = p == phonetics::kSilence ? 3 : topology.states_per_phone;
    hmm.transitions = Eigen::MatrixXd::Zero(S + 2, S + 2);
    hmm.transitions(0, 1) = 1.0;
    for (int s = 1; s <= S; ++s) {
      hmm.states.push_back(static_cast<int>(model.states.size()));
      model.states.push_back(flat);
      hmm.transitions(s, s) = 0.6;
      hmm.transitions(s, s + 1) = 0.4;
    }
    if (topology.phone_skips && S >= 3 && p != phonetics::kSilence)
      hmm.transitions(1, 2) = 0.3, hmm.transitions(1, 3) = 0.1;
  }
  // HTK tutorial's silence: a skip over the middle state and a way back, so that long and
  // irregular silences need not pass through the states in order.
  Eigen::MatrixXd& sil = model.hmms[phonetics::kSilence].transitions;
  sil(1, 1) = 0.6, sil(1, 2) = 0.2, sil(1, 3) = 0.2;
  sil(3, 1) = 0.2, sil(3, 3) = 0.6, sil(3, 4) = 0.2;
  PhoneHmm& sp = model.hmms[kShortPauseHmm];
  sp.states = {model.hmms[phonetics::kSilence].states[1]};
  sp.transitions = Eigen::MatrixXd::Zero(3, 3);
  sp.transitions(0, 1) = 0.7, sp.transitions(0, 2) = 0.3;
  sp.transitions(1, 1) = 0.6, sp.transitions(1, 2) = 0.4;
  model.phone_bigram = Eigen::MatrixXd::Constant(kBigramSize, kBigramSize, -std::log(double(kBigramSize)));
  return model;
}

void AcousticModel::validate(const std::filesystem::path& file) const {
  const auto fail = [&](const std::string& why) { throw Error("invalid aligner model: " + why, file); };
  const Eigen::Index D = dim();
  if (D <= 0) fail("no feature dimensions");
  if (!all_finite(variance_floor) || (variance_floor.array() <= 0.0).any()) fail("variance floor not positive");
  if (states.empty()) fail("no states");
  if (!(posterior_boundary_scale >= 0.0 && posterior_boundary_scale <= 1.0))
    fail("posterior boundary scale not in [0, 1]");
  for (std::size_t i = 0; i < states.size(); ++i) {
    const DiagonalGmm& g = states[i];
    const std::string name = "state " + std::to_string(i);
    if (g.components() <= 0) fail(name + " has no mixture components");
    if (g.means.rows() != g.components() || g.variances.rows() != g.components() || g.means.cols() != D ||
        g.variances.cols() != D)
      fail(name + " has the wrong dimensions");
    if (!all_finite(g.weights) || !all_finite(g.means) || !all_finite(g.variances)) fail(name + " is not finite");
    if ((g.weights.array() <= 0.0).any() || std::abs(g.weights.sum() - 1.0) > 1e-6)
      fail(name + " mixture weights do not sum to 1");
    if ((g.variances.array() <= 0.0).any()) fail(name + " has a non-positive variance");
  }
  const auto check_pronunciation = [&](const std::string& word, const std::vector<phonetics::PhoneId>& phones) {
    if (phones.empty()) fail("word '" + word + "' has an empty pronunciation");
    for (phonetics::PhoneId p : phones)
      if (p >= phonetics::kPhoneCount) fail("word '" + word + "' has an unknown phone");
  };
  for (std::size_t w = 0; w < word_hmms.size(); ++w) {
    const WordHmm& word = word_hmms[w];
    const std::string name = "word HMM " + std::to_string(w);
    check_pronunciation(name, word.pronunciation);
    if (word.states_per_phone < 1 || word.states_per_phone > static_cast<int>(kMaxStatesPerPhone))
      fail(name + " has an implausible number of states per phone");
    if (static_cast<std::size_t>(word.hmm.emitting()) !=
            word.pronunciation.size() * static_cast<std::size_t>(word.states_per_phone) ||
        static_cast<std::uint32_t>(word.hmm.emitting()) > kMaxWordHmmStates)
      fail(name + " does not have its phones' states");
    if (w > 0 && !(word_hmms[w - 1].pronunciation < word.pronunciation)) fail("word HMMs are not sorted and distinct");
  }
  if (word_hmms.size() > kMaxWordHmms) fail("too many word HMMs");
  for (int h = 0; h < hmm_count(); ++h) {
    const PhoneHmm& hmm = this->hmm(h);
    const std::string name = h == kShortPauseHmm ? std::string("sp")
                             : h < kHmmCount ? std::string(phonetics::phone_name(static_cast<phonetics::PhoneId>(h)))
                                             : "word HMM " + std::to_string(h - kHmmCount);
    const int S = hmm.emitting();
    if (S <= 0) fail(name + " has no states");
    if (hmm.transitions.rows() != S + 2 || hmm.transitions.cols() != S + 2)
      fail(name + " transitions have the wrong size");
    if (!all_finite(hmm.transitions) || (hmm.transitions.array() < 0.0).any())
      fail(name + " transitions are not probabilities");
    for (int s : hmm.states)
      if (s < 0 || static_cast<std::size_t>(s) >= states.size()) fail(name + " refers to a missing state");
    for (int r = 0; r <= S; ++r)
      if (std::abs(hmm.transitions.row(r).sum() - 1.0) > 1e-6) fail(name + " transition row does not sum to 1");
    if (hmm.transitions.col(0).any() || hmm.transitions.row(S + 1).any())
      fail(name + " has transitions into its entry or out of its exit");
  }
  if (phone_bigram.rows() != kBigramSize || phone_bigram.cols() != kBigramSize) fail("phone bigram has the wrong size");
  if (phone_bigram.array().isNaN().any() || (phone_bigram.array() > 1e-9).any())
    fail("phone bigram is not log probabilities");
  for (const ScoreStatistics* stats : {&scores, &mismatches, &local_mismatches, &wrong_local_mismatches})
    if (!std::isfinite(stats->mean) || !std::isfinite(stats->stddev) || !std::isfinite(stats->minimum) ||
        !std::isfinite(stats->maximum) || stats->stddev < 0.0)
      fail("score statistics are not finite");
  if (feature_config.empty()) fail("no feature configuration");
  for (const auto& [word, variants] : pronunciations) {
    if (word.empty() || variants.empty()) fail("empty entry in the pronunciations");
    for (const auto& phones : variants) check_pronunciation(word, phones);
  }
}

int AcousticModel::find_word_hmm(std::span<const phonetics::PhoneId> pronunciation) const {
  const auto it = std::lower_bound(
      word_hmms.begin(), word_hmms.end(), pronunciation, [](const WordHmm& w, std::span<const phonetics::PhoneId> p) {
        return std::lexicographical_compare(w.pronunciation.begin(), w.pronunciation.end(), p.begin(), p.end());
      });
  if (it == word_hmms.end() ||
      !std::equal(it->pronunciation.begin(), it->pronunciation.end(), pronunciation.begin(), pronunciation.end()))
    return -1;
  return kHmmCount + static_cast<int>(it - word_hmms.begin());
}

void AcousticModel::save(const std::filesystem::path& path) const {
  validate(path);
  Writer w;
  w.bytes_.append(kMagic);
  w.put(kVersion);
  w.put_string(feature_config);
  const auto D = static_cast<std::uint32_t>(dim());
  w.put(D);
  w.put_doubles(variance_floor.data(), D);
  w.put<std::uint32_t>(static_cast<std::uint32_t>(states.size()));
  for (const DiagonalGmm& g : states) {
    w.put<std::uint32_t>(static_cast<std::uint32_t>(g.components()));
    w.put_doubles(g.weights.data(), g.weights.size());
    w.put_doubles(g.means.data(), g.means.size());
    w.put_doubles(g.variances.data(), g.variances.size());
  }
  w.put<std::uint32_t>(kHmmCount);
  const auto put_hmm = [&](const PhoneHmm& hmm) {
    w.put<std::uint32_t>(static_cast<std::uint32_t>(hmm.emitting()));
    for (int s : hmm.states) w.put<std::uint32_t>(static_cast<std::uint32_t>(s));
    w.put_doubles(hmm.transitions.data(), hmm.transitions.size());
  };
  const auto put_phones = [&](const std::vector<phonetics::PhoneId>& phones) {
    w.put<std::uint32_t>(static_cast<std::uint32_t>(phones.size()));
    for (phonetics::PhoneId p : phones) w.put<std::uint8_t>(p);
  };
  for (const PhoneHmm& hmm : hmms) put_hmm(hmm);
  w.put_doubles(phone_bigram.data(), phone_bigram.size());
  const auto put_statistics = [&](const ScoreStatistics& stats) {
    w.put(stats.mean);
    w.put(stats.stddev);
    w.put(stats.minimum);
    w.put(stats.maximum);
    w.put<std::uint64_t>(stats.count);
  };
  put_statistics(scores);
  put_statistics(mismatches);
  w.put<std::uint32_t>(static_cast<std::uint32_t>(pronunciations.size()));
  for (const auto& [word, variants] : pronunciations) {
    w.put_string(word);
    w.put<std::uint32_t>(static_cast<std::uint32_t>(variants.size()));
    for (const auto& phones : variants) put_phones(phones);
  }
  w.put<std::uint32_t>(static_cast<std::uint32_t>(word_hmms.size()));
  for (const WordHmm& word : word_hmms) {
    put_phones(word.pronunciation);
    w.put<std::uint32_t>(static_cast<std::uint32_t>(word.states_per_phone));
    put_hmm(word.hmm);
  }
  w.put<std::uint32_t>(static_cast<std::uint32_t>(boundary_corrections.shifts().size()));
  for (const auto& [pair, shift] : boundary_corrections.shifts()) {
    w.put<std::uint8_t>(pair.first);
    w.put<std::uint8_t>(pair.second);
    w.put(shift.seconds);
    w.put<std::uint64_t>(shift.count);
  }
  w.put(posterior_boundary_scale);
  put_statistics(local_mismatches);
  w.put<std::uint32_t>(static_cast<std::uint32_t>(boundary_corrections.word_pair_shifts().size()));
  for (const auto& [pair, shift] : boundary_corrections.word_pair_shifts()) {
    w.put_string(pair.first);
    w.put_string(pair.second);
    w.put(shift.seconds);
    w.put<std::uint64_t>(shift.count);
  }
  put_statistics(wrong_local_mismatches);
  const std::string bytes = w.finish();
  write_atomically(
      path, [&](std::ostream& os) { os.write(bytes.data(), static_cast<std::streamsize>(bytes.size())); }, true);
}

namespace {

AcousticModel parse_model(const std::string& bytes, const std::filesystem::path& path) {
  if (bytes.size() < kMagic.size() || std::string_view(bytes).substr(0, kMagic.size()) != kMagic)
    throw Error("not a lipmotion aligner model", path);
  if (bytes.size() < kMagic.size() + sizeof(std::uint32_t) + sizeof(std::uint64_t))
    throw Error("aligner model is truncated", path);
  Reader header(std::string_view(bytes).substr(kMagic.size()), path);
  const auto version = header.get<std::uint32_t>();
  if (version < kOldestVersion || version > kVersion)
    throw Error("aligner model version " + std::to_string(version) + " is not supported (this program reads versions " +
                    std::to_string(kOldestVersion) + " to " + std::to_string(kVersion) + ")",
                path);
  const std::size_t body = bytes.size() - sizeof(std::uint64_t);
  std::uint64_t stored_sum = 0;
  std::memcpy(&stored_sum, bytes.data() + body, sizeof stored_sum);
  if (fnv1a(bytes.data(), body) != stored_sum)
    throw Error("aligner model is corrupt or truncated (checksum mismatch)", path);

  Reader r(std::string_view(bytes).substr(kMagic.size() + sizeof(std::uint32_t),
                                          body - kMagic.size() - sizeof(std::uint32_t)),
           path);
  AcousticModel model;
  model.feature_config = r.get_string(kMaxConfigBytes);
  const auto D = r.get_count(kMaxDim, "feature dimension");
  model.variance_floor.resize(D);
  r.get_doubles(model.variance_floor.data(), D);
  model.states.resize(r.get_count(kMaxStates, "state count"));
  for (DiagonalGmm& g : model.states) {
    const auto K = r.get_count(kMaxComponents, "mixture size");
    g.weights.resize(K);
    g.means.resize(K, D);
    g.variances.resize(K, D);
    r.get_doubles(g.weights.data(), K);
    r.get_doubles(g.means.data(), std::size_t{K} * D);
    r.get_doubles(g.variances.data(), std::size_t{K} * D);
  }
  if (r.get<std::uint32_t>() != kHmmCount) throw Error("not a valid aligner model (wrong number of phone HMMs)", path);
  const auto get_hmm = [&](PhoneHmm& hmm, std::uint32_t max_states) {
    const auto S = r.get_count(max_states, "HMM size");
    hmm.states.resize(S);
    for (int& s : hmm.states) s = static_cast<int>(r.get_count(kMaxStates, "state index"));
    hmm.transitions.resize(S + 2, S + 2);
    r.get_doubles(hmm.transitions.data(), hmm.transitions.size());
  };
  const auto get_phones = [&](std::vector<phonetics::PhoneId>& phones) {
    phones.resize(r.get_count(kMaxPhonesPerWord, "pronunciation length"));
    for (phonetics::PhoneId& p : phones) p = r.get<std::uint8_t>();
  };
  for (PhoneHmm& hmm : model.hmms) get_hmm(hmm, kMaxHmmStates);
  model.phone_bigram.resize(kBigramSize, kBigramSize);
  r.get_doubles(model.phone_bigram.data(), model.phone_bigram.size());
  const auto get_statistics = [&](ScoreStatistics& stats) {
    stats.mean = r.get<double>();
    stats.stddev = r.get<double>();
    stats.minimum = r.get<double>();
    stats.maximum = r.get<double>();
    stats.count = r.get<std::uint64_t>();
  };
  get_statistics(model.scores);
  get_statistics(model.mismatches);
  const auto words = r.get_count(kMaxWords, "word count");
  for (std::uint32_t i = 0; i < words; ++i) {
    std::string word = r.get_string(kMaxConfigBytes);
    auto& variants = model.pronunciations[std::move(word)];
    variants.resize(r.get_count(kMaxVariants, "pronunciation count"));
    for (auto& phones : variants) get_phones(phones);
  }
  if (version >= 2) {
    model.word_hmms.resize(r.get_count(kMaxWordHmms, "word HMM count"));
    for (WordHmm& word : model.word_hmms) {
      get_phones(word.pronunciation);
      word.states_per_phone = static_cast<int>(r.get_count(kMaxStatesPerPhone, "states per phone"));
      get_hmm(word.hmm, kMaxWordHmmStates);
    }
  }
  if (version >= 3) {
    const std::uint32_t pairs = r.get_count(static_cast<std::uint32_t>(phonetics::kPhoneCount * phonetics::kPhoneCount),
                                            "boundary correction count");
    for (std::uint32_t i = 0; i < pairs; ++i) {
      const auto left = r.get<std::uint8_t>();
      const auto right = r.get<std::uint8_t>();
      const auto seconds = r.get<double>();
      const auto count = r.get<std::uint64_t>();
      if (left >= phonetics::kPhoneCount || right >= phonetics::kPhoneCount || !std::isfinite(seconds) ||
          std::abs(seconds) > 1.0)
        throw Error("not a valid aligner model (bad boundary correction)", path);
      model.boundary_corrections.set({left, right}, {seconds, static_cast<std::size_t>(count)});
    }
  }
  if (version >= 4) model.posterior_boundary_scale = r.get<double>();
  if (version >= 5) get_statistics(model.local_mismatches);
  if (version >= 6) {
    const std::uint32_t pairs = r.get_count(kMaxWords, "word pair correction count");
    for (std::uint32_t i = 0; i < pairs; ++i) {
      std::string left = r.get_string(kMaxConfigBytes);
      std::string right = r.get_string(kMaxConfigBytes);
      const auto seconds = r.get<double>();
      const auto count = r.get<std::uint64_t>();
      if (!std::isfinite(seconds) || std::abs(seconds) > 1.0)
        throw Error("not a valid aligner model (bad word pair boundary correction)", path);
      model.boundary_corrections.set(WordPair{std::move(left), std::move(right)},
                                     {seconds, static_cast<std::size_t>(count)});
    }
  }
  if (version >= 7) get_statistics(model.wrong_local_mismatches);
  if (!r.at_end()) throw Error("not a valid aligner model (unexpected bytes at the end)", path);
  model.validate(path);
  return model;
}

}  // namespace

AcousticModel AcousticModel::load(const std::filesystem::path& path) {
  return reading(path, [&]() { return parse_model(read_file(path), path); });
}

}  // namespace lipmotion::align
