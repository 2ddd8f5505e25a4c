// Issue 12, "Conditioning on the audio" (docs/experiments/realism.md): does a ridge regression from
// the clip's audio to DPDS's residual bring the generated face past the discriminator within the
// L1 bound? An experiment driver, not a product: 5 folds of the tracks given (seed 2007, as
// `lipmotion evaluate --folds 5`), DPDS with the default FitOptions per fold, its plain and default
// (motion-filtered) paths for every clip, audio features per video frame, ridge regression on each
// fold's training clips only, scored on the fold test clips in evaluate's order.
//
//   audiomotion TRACK_DIR VIDEO_DIR FACE_AAM CACHE_DIR [COMMAND ...]
//     paths                      fit DPDS per fold, cache the paths (CACHE_DIR/fold*.bin)
//     audio                      audio features per clip (CACHE_DIR/audio.bin)
//     base                       the plain and default paths' figures (the check against evaluate)
//     ridge BASE K [CLASSES]     BASE plain|default: path + ridge prediction of (real − path) from the
//                                audio features stacked over ±K frames; CLASSES 1: the features also
//                                times a one-hot of the frame's phone class (a per-class ridge)
//     sweep BASE K CLASSES S...  the same path + S × a real residual segment of a training clip of the
//                                fold (its real track − its cross-fitted audio-conditioned path,
//                                around its own mean), a clip drawn per test clip from a fixed seed
//                                (ORACLE=α first adds α × the test clip's own residual: a bound;
//                                HP_SIGMA=σ keeps only the segment's part faster than a Gaussian of σ frames)
//   Scoring prints, with BY_MEASURE=1, the AUC through each window measure alone and, with
//   SHIFTS=1, each measure's generated-minus-real window mean (in real SDs) and SD ratio per feature.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <fmt/core.h>
#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "audio/mfcc.hpp"
#include "audio/mfcc_options.hpp"
#include "dynamics/model.hpp"
#include "eval/discriminator.hpp"
#include "eval/evaluation.hpp"
#include "eval/folds.hpp"
#include "eval/interval.hpp"
#include "eval/metrics.hpp"
#include "eval/mouth_opening.hpp"
#include "export/face_geometry.hpp"
#include "face/aam_model.hpp"
#include "media/audio_decoder.hpp"
#include "phonetics/phone_set.hpp"
#include "track/track.hpp"
#include "track/track_io.hpp"

using namespace lipmotion;
namespace fs = std::filesystem;
using Eigen::MatrixXd;
using Eigen::VectorXd;

namespace {

constexpr std::size_t kFolds = 5;

void write_matrices(const fs::path& file, const std::vector<MatrixXd>& ms) {
  std::ofstream out(file, std::ios::binary);
  const std::uint64_t n = ms.size();
  out.write(reinterpret_cast<const char*>(&n), sizeof n);
  for (const MatrixXd& m : ms) {
    const std::int64_t r = m.rows(), c = m.cols();
    out.write(reinterpret_cast<const char*>(&r), sizeof r);
    out.write(reinterpret_cast<const char*>(&c), sizeof c);
    out.write(reinterpret_cast<const char*>(m.data()), static_cast<std::streamsize>(sizeof(double) * r * c));
  }
}

std::vector<MatrixXd> read_matrices(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + file.string());
  std::uint64_t n = 0;
  in.read(reinterpret_cast<char*>(&n), sizeof n);
  std::vector<MatrixXd> ms(n);
  for (MatrixXd& m : ms) {
    std::int64_t r = 0, c = 0;
    in.read(reinterpret_cast<char*>(&r), sizeof r);
    in.read(reinterpret_cast<char*>(&c), sizeof c);
    m.resize(r, c);
    in.read(reinterpret_cast<char*>(m.data()), static_cast<std::streamsize>(sizeof(double) * r * c));
  }
  return ms;
}

struct Data {
  std::vector<fs::path> files;
  std::vector<std::string> ids;
  std::vector<track::Track> tracks;
  std::vector<eval::Partition> partitions;
  std::vector<int> fold_of;  // the fold each clip is a test clip of
};

Data load(const fs::path& track_dir) {
  Data d;
  d.files = track::expand_track_paths({track_dir});
  d.tracks = track::read_tracks(d.files);
  for (const auto& f : d.files) d.ids.push_back(eval::sequence_id(f));
  d.partitions = eval::k_fold_partitions(d.tracks.size(), kFolds, eval::kDefaultSeed);
  d.fold_of.assign(d.tracks.size(), -1);
  for (std::size_t p = 0; p < d.partitions.size(); ++p)
    for (std::size_t i : d.partitions[p].test) d.fold_of[i] = static_cast<int>(p);
  return d;
}

fs::path path_cache(const fs::path& cache, std::size_t fold, const std::string& base) {
  return cache / fmt::format("fold{}_{}.bin", fold, base);
}

void make_paths(const Data& d, const fs::path& cache) {
  for (std::size_t p = 0; p < d.partitions.size(); ++p) {
    if (fs::exists(path_cache(cache, p, "default"))) continue;
    std::vector<track::Track> training;
    for (std::size_t i : d.partitions[p].train) training.push_back(d.tracks[i]);
    auto model = dynamics::make_model(dynamics::ModelKind::dpds);
    dynamics::FitOptions fit;
    fit.threads = 1;
    model->fit(training, fit);
    std::vector<MatrixXd> plain, filtered;
    for (std::size_t i = 0; i < d.tracks.size(); ++i) {
      std::vector<phonetics::PhoneId> phones = d.tracks[i].phones;
      for (auto& ph : phones) ph = model->parents()[ph];
      plain.push_back(model->most_likely(phones, dynamics::Generation::plain, dynamics::kDefaultResidualSeed + i));
      filtered.push_back(
          model->most_likely(phones, dynamics::Generation::motion_filtered, dynamics::kDefaultResidualSeed + i));
    }
    write_matrices(path_cache(cache, p, "plain"), plain);
    write_matrices(path_cache(cache, p, "default"), filtered);
    std::cerr << "fold " << p << " fitted\n";
  }
}

// Per video frame: the MFCC statics (c1 … c12, E) averaged over the frame's four 10 ms frames,
// mean-normalised over the utterance, then their deltas at the video rate (HTK regression, ±2).
void make_audio(const Data& d, const fs::path& video_dir, const fs::path& cache) {
  const fs::path file = cache / "audio.bin";
  if (fs::exists(file)) return;
  audio::MfccOptions options;
  options.set("TARGETKIND", "MFCC_E");
  options.validate();
  std::vector<MatrixXd> all;
  for (std::size_t i = 0; i < d.tracks.size(); ++i) {
    const media::AudioClip clip = media::decode_audio(video_dir / (d.ids[i] + ".mpg"), options.sample_rate);
    const FeatureMatrix mfcc = audio::compute_mfcc(clip, options, 1);
    const Eigen::Index T = static_cast<Eigen::Index>(d.tracks[i].frames());
    const Eigen::Index q = mfcc.cols();
    MatrixXd s(T, q);
    for (Eigen::Index t = 0; t < T; ++t) {
      VectorXd sum = VectorXd::Zero(q);
      for (Eigen::Index j = 0; j < 4; ++j) {
        const Eigen::Index a = std::min<Eigen::Index>(4 * t + j, mfcc.rows() - 1);
        sum += mfcc.row(a).transpose();
      }
      s.row(t) = sum.transpose() / 4.0;
    }
    s.rowwise() -= s.colwise().mean();
    const FeatureMatrix delta = audio::regression_deltas(s, 2);
    MatrixXd f(T, 2 * q);
    f << s, delta;
    all.push_back(f);
    if (i % 50 == 0) std::cerr << "audio " << i << " (" << mfcc.rows() << " mfcc frames, " << T << " video)\n";
  }
  write_matrices(file, all);
}

// The stacked design of one clip: per frame, the audio features of frames t − K … t + K (edge
// frames replicated), then a 1; with classes, the same block again for each phone class times
// the frame's one-hot class.
int phone_class(phonetics::PhoneId phone);
constexpr int kClasses = 6;

MatrixXd design(const MatrixXd& audio, const std::vector<phonetics::PhoneId>& phones, int K, bool classes) {
  const Eigen::Index T = audio.rows(), q = audio.cols();
  const Eigen::Index block = (2 * K + 1) * q;
  const Eigen::Index cols = classes ? block * (1 + kClasses) + kClasses + 1 : block + 1;
  MatrixXd x = MatrixXd::Zero(T, cols);
  for (Eigen::Index t = 0; t < T; ++t) {
    for (int k = -K; k <= K; ++k) {
      const Eigen::Index s = std::clamp<Eigen::Index>(t + k, 0, T - 1);
      x.block(t, (k + K) * q, 1, q) = audio.row(s);
    }
    if (classes) {
      const int c = phone_class(phones[static_cast<std::size_t>(t)]);
      x.block(t, block * (1 + c), 1, block) = x.block(t, 0, 1, block);
      x(t, block * (1 + kClasses) + c) = 1.0;
    }
    x(t, cols - 1) = 1.0;
  }
  return x;
}

// Coarse visemic classes: silence, bilabial, labiodental, open vowel, other vowel, other consonant.
int phone_class(phonetics::PhoneId phone) {
  const std::string name{phonetics::phone_name(phone)};
  if (name == "SIL" || name == "SP" || name == "BR" || name == "sil" || name == "sp") return 0;
  if (name == "P" || name == "B" || name == "M") return 1;
  if (name == "F" || name == "V") return 2;
  if (name == "AA" || name == "AE" || name == "AH" || name == "AO" || name == "AW" || name == "AY") return 3;
  static const char* vowels[] = {"EH", "ER", "EY", "IH", "IY", "OW", "OY", "UH", "UW"};
  for (const char* v : vowels)
    if (name == v) return 4;
  return 5;
}

struct Gram {
  MatrixXd xx, xy;
  void add(const MatrixXd& x, const MatrixXd& y) {
    if (xx.size() == 0) {
      xx = MatrixXd::Zero(x.cols(), x.cols());
      xy = MatrixXd::Zero(x.cols(), y.cols());
    }
    xx.selfadjointView<Eigen::Lower>().rankUpdate(x.transpose());
    xy.noalias() += x.transpose() * y;
  }
};

// Ridge weights for every λ: the last column (the 1) unpenalised; features standardised by `scale`
// (the penalty is λ Σ (scale_j w_j)²).
MatrixXd ridge(const Gram& g, const VectorXd& scale2, double lambda) {
  MatrixXd a = g.xx.selfadjointView<Eigen::Lower>();
  for (Eigen::Index j = 0; j + 1 < a.rows(); ++j) a(j, j) += lambda * scale2(j) + 1e-9;
  a(a.rows() - 1, a.rows() - 1) += 1e-9;
  return a.ldlt().solve(g.xy);
}

const std::vector<double> kLambdas = {1, 3, 10, 30, 100, 300, 1000, 3000, 10000, 30000, 100000};

// Per fold: the fitted prediction for every clip: test clips of the fold from the ridge fitted on
// all its training clips (λ per face feature chosen by 4-fold cross-validation inside them, by
// squared error), training clips from their inner fold's ridge (cross-fitted). Returns [fold][clip].
std::vector<std::vector<MatrixXd>> predict(const Data& d, const fs::path& cache, const std::string& base, int K,
                                           bool classes, std::vector<std::vector<double>>* chosen) {
  const auto audio = read_matrices(cache / "audio.bin");
  std::vector<std::vector<MatrixXd>> out(kFolds);
  for (std::size_t p = 0; p < kFolds; ++p) {
    const auto paths = read_matrices(path_cache(cache, p, base));
    const auto& part = d.partitions[p];
    if (std::getenv("NO_AUDIO")) {  // a control: the path itself, no regression
      out[p] = paths;
      continue;
    }
    std::vector<MatrixXd> xs(d.tracks.size()), ys(d.tracks.size());
    for (std::size_t i = 0; i < d.tracks.size(); ++i) {
      xs[i] = design(audio[i], d.tracks[i].phones, K, classes);
      ys[i] = d.tracks[i].features - paths[i];
    }
    // Feature scales over the training clips.
    const Eigen::Index cols = xs[0].cols();
    VectorXd sum = VectorXd::Zero(cols), sum2 = VectorXd::Zero(cols);
    double n = 0;
    for (std::size_t i : part.train) {
      sum += xs[i].colwise().sum().transpose();
      sum2 += xs[i].array().square().colwise().sum().matrix().transpose();
      n += static_cast<double>(xs[i].rows());
    }
    VectorXd scale2 = (sum2 / n - (sum / n).array().square().matrix()).cwiseMax(1e-12);
    // Inner folds of the training clips.
    const std::size_t inner = 4;
    const auto order = eval::shuffled_indices(part.train.size(), 77 + p);
    std::vector<int> inner_of(d.tracks.size(), -1);
    for (std::size_t j = 0; j < order.size(); ++j) inner_of[part.train[order[j]]] = static_cast<int>(j % inner);
    std::vector<Gram> grams(inner);
    Gram total;
    for (std::size_t i : part.train) {
      grams[static_cast<std::size_t>(inner_of[i])].add(xs[i], ys[i]);
      total.add(xs[i], ys[i]);
    }
    const Eigen::Index dim = ys[0].cols();
    MatrixXd sse = MatrixXd::Zero(static_cast<Eigen::Index>(kLambdas.size()), dim);
    std::vector<std::vector<MatrixXd>> inner_weights(inner);
    for (std::size_t f = 0; f < inner; ++f) {
      Gram g;
      g.xx = total.xx - grams[f].xx;
      g.xy = total.xy - grams[f].xy;
      for (std::size_t l = 0; l < kLambdas.size(); ++l) {
        inner_weights[f].push_back(ridge(g, scale2, kLambdas[l]));
        for (std::size_t i : part.train)
          if (inner_of[i] == static_cast<int>(f))
            sse.row(static_cast<Eigen::Index>(l)) +=
                (ys[i] - xs[i] * inner_weights[f][l]).array().square().colwise().sum().matrix();
      }
    }
    std::vector<Eigen::Index> best(static_cast<std::size_t>(dim));
    std::vector<double> lam;
    for (Eigen::Index k = 0; k < dim; ++k) {
      sse.col(k).minCoeff(&best[static_cast<std::size_t>(k)]);
      lam.push_back(kLambdas[static_cast<std::size_t>(best[static_cast<std::size_t>(k)])]);
    }
    if (chosen) chosen->push_back(lam);
    MatrixXd w(cols, dim), wi(cols, dim);
    std::vector<MatrixXd> full;
    for (std::size_t l = 0; l < kLambdas.size(); ++l) full.push_back(ridge(total, scale2, kLambdas[l]));
    for (Eigen::Index k = 0; k < dim; ++k)
      w.col(k) = full[static_cast<std::size_t>(best[static_cast<std::size_t>(k)])].col(k);
    out[p].resize(d.tracks.size());
    for (std::size_t i = 0; i < d.tracks.size(); ++i) {
      if (inner_of[i] >= 0) {
        for (Eigen::Index k = 0; k < dim; ++k)
          wi.col(k) = inner_weights[static_cast<std::size_t>(inner_of[i])]
                                   [static_cast<std::size_t>(best[static_cast<std::size_t>(k)])]
                                       .col(k);
        out[p][i] = paths[i] + xs[i] * wi;
      } else {
        out[p][i] = paths[i] + xs[i] * w;
      }
    }
    // SMOOTH=n: the predicted residual (prediction − path) smoothed by n passes of [¼ ½ ¼] (edges
    // replicated), against the jumps of the per-class ridge at phone-class boundaries.
    if (const char* smooth = std::getenv("SMOOTH"))
      for (std::size_t i = 0; i < d.tracks.size(); ++i) {
        MatrixXd r = out[p][i] - paths[i];
        for (int pass = 0; pass < std::stoi(smooth); ++pass) {
          const MatrixXd x = r;
          for (Eigen::Index t = 0; t < r.rows(); ++t)
            r.row(t) = 0.25 * x.row(std::max<Eigen::Index>(t - 1, 0)) + 0.5 * x.row(t) +
                       0.25 * x.row(std::min<Eigen::Index>(t + 1, r.rows() - 1));
        }
        out[p][i] = paths[i] + r;
      }
    std::cerr << "fold " << p << " ridge done\n";
  }
  return out;
}

// Scores the fold test clips' generated tracks (gen[i] for clip i) as evaluate does.
void score(const Data& d, const std::vector<MatrixXd>& gen, const exports::FaceGeometry& face,
           const std::string& name) {
  const Eigen::Index dim = d.tracks[0].dim();
  std::vector<double> l1, rms, vel, acc, cor;
  std::vector<FeatureMatrix> real, generated;
  std::vector<std::vector<phonetics::PhoneId>> phones;
  for (const auto& part : d.partitions) {
    eval::TrajectoryComparison c(dim);
    for (std::size_t i : part.test) {
      c.add(gen[i], d.tracks[i].features);
      real.push_back(d.tracks[i].features);
      generated.push_back(gen[i]);
      phones.push_back(d.tracks[i].phones);
    }
    l1.push_back(c.l1());
    rms.push_back(c.rms());
    vel.push_back(c.velocity_ratio());
    acc.push_back(c.acceleration_ratio());
    cor.push_back(c.correlation());
  }
  const auto mean = [](const std::vector<double>& v) {
    double s = 0;
    for (double x : v) s += x;
    return s / static_cast<double>(v.size());
  };
  const eval::Interval l1i = eval::t_interval(l1, eval::kConfidence);
  const eval::MouthOpening rm = eval::mouth_opening(face, real, phones);
  const eval::MouthOpening gm = eval::mouth_opening(face, generated, phones);
  eval::DiscriminatorOptions options;
  options.fps = d.tracks[0].fps.value();
  const auto all = eval::discriminate(real, generated, options);
  eval::DiscriminatorOptions first = options;
  first.features = {0};
  const auto one = eval::discriminate(real, generated, first);
  fmt::print(
      "RESULT\t{}\tl1 {:.3f} [{:.3f}, {:.3f}]\trms {:.3f}\tvel {:.3f}\tacc {:.3f}\tcorr {:.3f}\topen {:.4f} (real "
      "{:.4f}, {:.3f})\tbilabial {:.4f} (real {:.4f})\tsilence {:.4f} (real {:.4f})\tauc_all {:.3f} [{:.3f}, "
      "{:.3f}]\tauc_first {:.3f} [{:.3f}, {:.3f}]\n",
      name, l1i.mean, l1i.low, l1i.high, mean(rms), mean(vel), mean(acc), mean(cor),
      gm.of(eval::MouthFrame::open_vowel), rm.of(eval::MouthFrame::open_vowel),
      gm.of(eval::MouthFrame::open_vowel) / rm.of(eval::MouthFrame::open_vowel), gm.of(eval::MouthFrame::bilabial),
      rm.of(eval::MouthFrame::bilabial), gm.of(eval::MouthFrame::silence), rm.of(eval::MouthFrame::silence),
      all.auc.mean, all.auc.low, all.auc.high, one.auc.mean, one.auc.low, one.auc.high);
  std::fflush(stdout);
  if (std::getenv("BY_MEASURE")) {  // all features, through one window measure at a time
    fmt::print("BY_MEASURE\t{}", name);
    for (const eval::WindowMeasure measure : eval::kWindowMeasures) {
      eval::DiscriminatorOptions one_measure = options;
      one_measure.measures = {measure};
      fmt::print("\t{} {:.3f}", eval::window_measure_name(measure),
                 eval::discriminate(real, generated, one_measure).auc.mean);
    }
    fmt::print("\n");
    std::fflush(stdout);
  }
  if (std::getenv("SHIFTS")) {  // per measure and face feature: (generated − real window mean) / real SD, SD ratio
    const auto windows = [&](const std::vector<FeatureMatrix>& tracks) {
      std::vector<Eigen::MatrixXd> all;
      Eigen::Index rows = 0;
      for (const FeatureMatrix& t : tracks) all.push_back(eval::window_features(t, options)), rows += all.back().rows();
      Eigen::MatrixXd out(rows, all.front().cols());
      rows = 0;
      for (const auto& w : all) out.middleRows(rows, w.rows()) = w, rows += w.rows();
      return out;
    };
    const Eigen::MatrixXd wr = windows(real), wg = windows(generated);
    const Eigen::RowVectorXd mr = wr.colwise().mean(), mg = wg.colwise().mean();
    const Eigen::RowVectorXd sr = (wr.rowwise() - mr).array().square().colwise().mean().sqrt();
    const Eigen::RowVectorXd sg = (wg.rowwise() - mg).array().square().colwise().mean().sqrt();
    for (std::size_t m = 0; m < eval::kWindowMeasures.size(); ++m) {
      fmt::print("SHIFTS\t{}\t{}", name, eval::window_measure_name(eval::kWindowMeasures[m]));
      for (Eigen::Index k = 0; k < dim; ++k) {
        const Eigen::Index c =
            k * static_cast<Eigen::Index>(eval::kWindowMeasures.size()) + static_cast<Eigen::Index>(m);
        fmt::print("\t{:+.2f}/{:.2f}", (mg(c) - mr(c)) / sr(c), sg(c) / sr(c));
      }
      fmt::print("\n");
    }
    std::fflush(stdout);
  }
  if (std::getenv("PER_FEATURE")) {
    fmt::print("PER_FEATURE\t{}", name);
    for (Eigen::Index k = 0; k < dim; ++k) {
      eval::DiscriminatorOptions one_feature = options;
      one_feature.features = {k};
      fmt::print("\t{:.3f}", eval::discriminate(real, generated, one_feature).auc.mean);
    }
    fmt::print("\n");
    std::fflush(stdout);
  }
}

MatrixXd gaussian_smoothed(const MatrixXd& x, double sigma) {
  const auto half = static_cast<Eigen::Index>(std::ceil(3.0 * sigma));
  VectorXd kernel(2 * half + 1);
  for (Eigen::Index k = -half; k <= half; ++k)
    kernel(k + half) = std::exp(-0.5 * static_cast<double>(k * k) / (sigma * sigma));
  kernel /= kernel.sum();
  MatrixXd out = MatrixXd::Zero(x.rows(), x.cols());
  for (Eigen::Index t = 0; t < x.rows(); ++t)
    for (Eigen::Index k = -half; k <= half; ++k)
      out.row(t) += kernel(k + half) * x.row(std::clamp<Eigen::Index>(t + k, 0, x.rows() - 1));
  return out;
}

std::vector<MatrixXd> test_paths(const Data& d, const fs::path& cache, const std::string& base) {
  std::vector<MatrixXd> gen(d.tracks.size());
  for (std::size_t p = 0; p < kFolds; ++p) {
    auto paths = read_matrices(path_cache(cache, p, base));
    for (std::size_t i : d.partitions[p].test) gen[i] = paths[i];
  }
  return gen;
}

}  // namespace

int main(int argc, char** argv) try {
  if (argc < 5) {
    std::cerr << "usage: audiomotion TRACK_DIR VIDEO_DIR FACE_AAM CACHE_DIR [COMMAND ...]\n";
    return 2;
  }
  const fs::path track_dir = argv[1], video_dir = argv[2], aam = argv[3], cache = argv[4];
  fs::create_directories(cache);
  const std::vector<std::string> args(argv + 5, argv + argc);
  const Data d = load(track_dir);
  std::cerr << d.tracks.size() << " tracks\n";
  const std::string command = args.empty() ? "base" : args[0];
  if (command == "paths") return make_paths(d, cache), 0;
  if (command == "audio") return make_audio(d, video_dir, cache), 0;
  const face::AamModel model = face::AamModel::load(aam);
  const exports::FaceGeometry face(model);
  if (command == "base") {
    for (const std::string base : {"plain", "default"}) score(d, test_paths(d, cache, base), face, base);
    return 0;
  }
  if (command == "ridge" || command == "sweep") {
    const std::string base = args.at(1);
    const int K = std::stoi(args.at(2));
    const bool classes = args.size() > 3 && args[3] == "1";
    std::vector<std::vector<double>> chosen;
    const auto pred = predict(d, cache, base, K, classes, &chosen);
    const auto audio = read_matrices(cache / "audio.bin");
    for (std::size_t p = 0; p < chosen.size(); ++p) {
      std::cerr << "fold " << p << " lambdas:";
      for (double l : chosen[p]) std::cerr << ' ' << l;
      std::cerr << '\n';
    }
    std::vector<MatrixXd> gen(d.tracks.size());
    for (std::size_t p = 0; p < kFolds; ++p)
      for (std::size_t i : d.partitions[p].test) gen[i] = pred[p][i];
    const std::string name = fmt::format("{} + audio ridge K={}{}", base, K, classes ? " x class" : "");
    if (command == "ridge") {
      score(d, gen, face, name);
      return 0;
    }
    // ORACLE=α: before the segments, α × the test clip's own residual (real − generated) is added:
    // an oracle of a predictor that explained that share more of it (a bound, not a generator).
    const double oracle = std::getenv("ORACLE") ? std::stod(std::getenv("ORACLE")) : 0.0;
    if (oracle != 0.0)
      for (std::size_t i = 0; i < d.tracks.size(); ++i)
        if (gen[i].size() > 0) gen[i] += oracle * (d.tracks[i].features - gen[i]);
    for (std::size_t a = 4; a < args.size(); ++a) {
      const double s = std::stod(args[a]);
      // HIGH_FROM=k0 HIGH_SCALE=sh: features k0 … d−1 get the segments × sh instead of × s.
      VectorXd scales = VectorXd::Constant(d.tracks[0].dim(), s);
      std::string label = fmt::format("{}", s);
      if (const char* from = std::getenv("HIGH_FROM")) {
        const double high = std::stod(std::getenv("HIGH_SCALE"));
        for (Eigen::Index k = std::stoi(from); k < scales.size(); ++k) scales(k) = high;
        label = fmt::format("{} (features {}+ x {})", s, from, high);
      }
      if (const char* match = std::getenv("MATCH")) label += fmt::format(" (nearest in {})", match);
      if (oracle != 0.0) label += fmt::format(" (oracle: own residual x {})", oracle);
      if (const char* sigma = std::getenv("HP_SIGMA")) label += fmt::format(" (high-passed, sigma {})", sigma);
      std::mt19937_64 rng(2026);
      std::vector<MatrixXd> noisy(d.tracks.size());
      for (std::size_t p = 0; p < kFolds; ++p) {
        const auto& train = d.partitions[p].train;
        for (std::size_t i : d.partitions[p].test) {
          std::size_t j = train[static_cast<std::size_t>(rng() % train.size())];
          // MATCH=audio: instead the training clip whose audio features are nearest frame for
          // frame (Euclidean over the clip); MATCH=phones: the one whose frames' phones differ
          // least (ties: the first in the fold's order).
          if (const char* match = std::getenv("MATCH")) {
            double best = std::numeric_limits<double>::infinity();
            for (std::size_t c : train) {
              double dist = 0;
              const Eigen::Index T = std::min(audio[i].rows(), audio[c].rows());
              if (std::string(match) == "audio")
                dist = (audio[i].topRows(T) - audio[c].topRows(T)).squaredNorm();
              else
                for (Eigen::Index t = 0; t < T; ++t)
                  dist += d.tracks[i].phones[static_cast<std::size_t>(t)] !=
                          d.tracks[c].phones[static_cast<std::size_t>(t)];
              if (dist < best) best = dist, j = c;
            }
          }
          MatrixXd r = d.tracks[j].features - pred[p][j];
          r.rowwise() -= r.colwise().mean();
          // HP_SIGMA=σ: only the segment's fast part, r less its Gaussian smoothing of σ frames
          // (edges replicated): the discriminator's one-second windows see nothing slower.
          if (const char* sigma = std::getenv("HP_SIGMA")) r -= gaussian_smoothed(r, std::stod(sigma));
          MatrixXd y = gen[i];
          for (Eigen::Index t = 0; t < y.rows(); ++t)
            y.row(t) += (r.row(std::min(t, r.rows() - 1)).array() * scales.transpose().array()).matrix();
          noisy[i] = y;
        }
      }
      score(d, noisy, face, fmt::format("{} + real residual segments x {}", name, label));
    }
    return 0;
  }
  std::cerr << "unknown command " << command << '\n';
  return 2;
} catch (const std::exception& e) {
  std::cerr << "audiomotion: " << e.what() << '\n';
  return 1;
}
