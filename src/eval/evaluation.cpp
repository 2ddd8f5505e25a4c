#include "eval/evaluation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <set>

#include <fmt/format.h>

#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "core/parallel.hpp"
#include "dynamics/tasks.hpp"
#include "eval/report.hpp"
#include "export/face_geometry.hpp"
#include "track/track_io.hpp"

namespace lipmotion::eval {
namespace fs = std::filesystem;
using dynamics::ModelKind;

namespace {

// An option that only some kinds have must be had by one of the chosen models. Whether a kind has
// it is `lipmotion train`'s rule (TrainOptions::validate), asked here rather than restated.
void check_option_applies(const std::vector<ModelKind>& models, const dynamics::FitOptions& only_that_option) {
  std::string refusal;
  for (const ModelKind kind : models) {
    dynamics::TrainOptions probe;
    probe.kind = kind;
    probe.fit = only_that_option;
    probe.inputs = {"tracks"};
    probe.output = "model.json";
    try {
      probe.validate();
      return;
    } catch (const UsageError& e) {
      refusal = e.what();
    }
  }
  throw UsageError(refusal + ", which --models does not list");
}

std::string name_of(std::span<const fs::path> sources, std::size_t index) {
  return index < sources.size() ? sources[index].string() : "track " + std::to_string(index + 1);
}

FoldResult evaluate_fold(std::span<const track::Track> tracks, std::span<const std::string> ids,
                         std::span<const fs::path> sources, const Partition& partition, ModelKind kind,
                         const dynamics::FitOptions& fit, const EvaluationSetup& plan) {
  std::vector<track::Track> training;
  std::vector<fs::path> training_sources;
  std::vector<FeatureMatrix> training_audio;
  training.reserve(partition.train.size());
  for (const std::size_t i : partition.train) {
    training.push_back(tracks[i]);
    if (i < sources.size()) training_sources.push_back(sources[i]);
    if (plan.audio) training_audio.push_back((*plan.audio)[i]);
  }
  const auto model = dynamics::make_model(kind);
  model->fit(training, fit, training_sources);
  if (plan.audio)
    model->fit_audio_conditioning(training, training_audio, fit.audio, plan.audio_recipe, fit.threads,
                                  training_sources);
  training = {};
  training_audio = {};

  const Eigen::Index d = tracks.front().dim();
  TrajectoryComparison pooled(d);
  double log_likelihood = 0.0;
  FoldResult result;
  for (const std::size_t i : partition.test) {
    // Phones the model did not fit are mapped to their backoff phone here, counted once for the
    // report, rather than warned about once per test sequence by the model.
    track::Track test = tracks[i];
    for (phonetics::PhoneId& phone : test.phones) {
      const phonetics::PhoneId parent = model->parents()[phone];
      result.backed_off_frames += parent != phone ? 1 : 0;
      phone = parent;
    }
    const FeatureMatrix generated = model->most_likely(test.phones, plan.generation, dynamics::kDefaultResidualSeed + i,
                                                       plan.audio ? &(*plan.audio)[i] : nullptr);
    if (!generated.allFinite())
      throw Error(fmt::format("the {} model generates values that are not finite for test sequence {}",
                              dynamics::kind_name(kind), ids[i]),
                  i < sources.size() ? sources[i] : fs::path{});
    const double sequence_log_likelihood = model->log_likelihood(test);
    if (!std::isfinite(sequence_log_likelihood))
      throw Error(fmt::format("the {} model gives test sequence {} a log-likelihood of {}", dynamics::kind_name(kind),
                              ids[i], sequence_log_likelihood),
                  i < sources.size() ? sources[i] : fs::path{});
    TrajectoryComparison sequence(d);
    sequence.add(generated, test.features);
    result.sequences.push_back(metric_values(sequence, sequence_log_likelihood));
    pooled.merge(sequence);
    result.generated.push_back(generated);
    log_likelihood += sequence_log_likelihood * static_cast<double>(test.frames());
  }
  result.values = metric_values(pooled, log_likelihood / static_cast<double>(pooled.frames()));
  result.feature_correlations = pooled.feature_correlations();
  if (std::isnan(value_of(result.values, Metric::velocity_ratio)))
    throw Error(
        "the real test tracks do not move (each feature constant within each sequence, or one-frame "
        "sequences): the velocity ratio is undefined");
  if (std::isnan(value_of(result.values, Metric::acceleration_ratio)))
    throw Error(
        "the real test tracks have no acceleration (no test sequence of 3 frames or more that bends): the "
        "acceleration ratio is undefined");
  return result;
}

// The real test tracks' mouth openings and every model's generated ones, by the test frames' phones.
void measure_mouths(std::span<const track::Track> tracks, Evaluation& evaluation) {
  const exports::FaceGeometry face(*evaluation.setup.face_model);
  std::vector<FeatureMatrix> real;
  std::vector<std::vector<phonetics::PhoneId>> phones;
  for (const Partition& partition : evaluation.setup.partitions)
    for (const std::size_t i : partition.test) {
      real.push_back(tracks[i].features);
      phones.push_back(tracks[i].phones);
    }
  evaluation.real_mouth = mouth_opening(face, real, phones);
  for (std::size_t k = 0; k < evaluation.setup.models.size(); ++k) {
    std::vector<FeatureMatrix> generated;
    for (const auto& partition : evaluation.results)
      generated.insert(generated.end(), partition[k].generated.begin(), partition[k].generated.end());
    evaluation.generated_mouth.push_back(mouth_opening(face, generated, phones));
  }
}

// Every model's generated test tracks against the real ones; then frees the generated tracks.
void run_discriminator(std::span<const track::Track> tracks, Evaluation& evaluation) {
  const EvaluationSetup& plan = evaluation.setup;
  DiscriminatorOptions options;
  options.fps = evaluation.fps.value();
  std::vector<FeatureMatrix> real;
  for (const Partition& partition : plan.partitions)
    for (const std::size_t i : partition.test) real.push_back(tracks[i].features);
  if (real.size() < 2 * options.folds) {
    evaluation.discriminator_problem =
        fmt::format("{} test sequences are too few for its {} folds", real.size(), options.folds);
    return;
  }
  try {
    for (std::size_t k = 0; k < plan.models.size(); ++k) {
      std::vector<FeatureMatrix> generated;
      for (auto& partition : evaluation.results)
        for (FeatureMatrix& track : partition[k].generated) generated.push_back(std::move(track));
      DiscriminatorSummary summary;
      summary.all_features = discriminate(real, generated, options);
      DiscriminatorOptions first = options;
      first.features = {0};
      summary.first_feature = discriminate(real, generated, first);
      for (const WindowMeasure measure : kWindowMeasures) {
        DiscriminatorOptions one = options;
        one.measures = {measure};
        summary.by_measure.push_back(discriminate(real, generated, one));
      }
      evaluation.discriminator.push_back(summary);
    }
  } catch (const Error& error) {
    evaluation.discriminator.clear();
    evaluation.discriminator_problem = error.what();
  }
  for (auto& partition : evaluation.results)
    for (FoldResult& result : partition) result.generated = {};
}

}  // namespace

void EvaluateOptions::validate() const {
  fit.validate();
  if (inputs.empty()) throw UsageError("no tracks given");
  if (output.empty()) throw UsageError("no report folder given (-o)");
  if (models.empty()) throw UsageError("no models given (--models)");
  const std::set<ModelKind> distinct(models.begin(), models.end());
  if (distinct.size() != models.size()) throw UsageError("--models lists a model twice");
  if (split && folds) throw UsageError("--folds and --split exclude each other (a split is one fixed partition)");
  if (split && seed) throw UsageError("--seed shuffles the folds; a fixed --split has nothing to shuffle");
  if (folds && *folds < 2) throw UsageError("--folds must be at least 2");
  if (folds && *folds > 100000) throw UsageError("--folds must be at most 100000");
  if (threads > 256) throw UsageError("--threads must be at most 256");
  if (audio && !dynamics::adds_audio_conditioning(generation))
    throw UsageError("--audio conditions the motion-filtered path: not with --plain or --live");
  if (fit.full_transition) {
    dynamics::FitOptions only;
    only.full_transition = true;
    check_option_applies(models, only);
  }
  if (fit.full_covariance) {
    dynamics::FitOptions only;
    only.full_covariance = true;
    check_option_applies(models, only);
  }
  if (fit.per_phone_output_noise) {
    dynamics::FitOptions only;
    only.per_phone_output_noise = fit.per_phone_output_noise;
    check_option_applies(models, only);
  }
}

std::string_view Evaluation::unit_name() const { return setup.fixed_split ? "test sequences" : "folds"; }

std::vector<std::vector<double>> Evaluation::unit_values(Metric metric) const {
  const auto m = static_cast<std::size_t>(metric);
  const std::size_t models = setup.models.size();
  std::vector<std::vector<double>> values(models);
  if (!setup.fixed_split) {
    for (const auto& partition : results)
      for (std::size_t k = 0; k < models; ++k) values[k].push_back(partition[k].values[m]);
    return values;
  }
  const std::vector<FoldResult>& only = results.front();
  for (std::size_t s = 0; s < setup.partitions.front().test.size(); ++s) {
    const bool defined =
        std::all_of(only.begin(), only.end(), [&](const FoldResult& r) { return std::isfinite(r.sequences[s][m]); });
    if (!defined) continue;
    for (std::size_t k = 0; k < models; ++k) values[k].push_back(only[k].sequences[s][m]);
  }
  return values;
}

void check_tracks(std::span<const track::Track> tracks, std::span<const fs::path> sources) {
  if (tracks.empty()) throw Error("no tracks to evaluate");
  const track::Track& first = tracks.front();
  for (std::size_t i = 0; i < tracks.size(); ++i) {
    const track::Track& track = tracks[i];
    const std::string name = name_of(sources, i);
    if (track.frames() == 0) throw Error("track has no frames", name);
    if (track.dim() == 0) throw Error("track has no feature columns: nothing to evaluate", name);
    if (track.dim() != first.dim())
      throw Error(
          fmt::format("track has {} features per frame but {} has {}", track.dim(), name_of(sources, 0), first.dim()),
          name);
    if (!(track.fps == first.fps))
      throw Error(fmt::format("track is at {} fps but {} is at {} fps", track.fps.to_string(), name_of(sources, 0),
                              first.fps.to_string()),
                  name);
    const auto unlabelled = std::find(track.phones.begin(), track.phones.end(), phonetics::kNoPhone);
    if (unlabelled != track.phones.end())
      throw Error(fmt::format("frame {} has no phone label (evaluation needs frame-labelled tracks)",
                              unlabelled - track.phones.begin()),
                  name);
  }
}

Evaluation cross_validate(std::span<const track::Track> tracks, std::span<const std::string> ids,
                          std::span<const fs::path> sources, EvaluationSetup setup) {
  check_tracks(tracks, sources);
  if (ids.size() != tracks.size()) throw Error("cross-validation: one id per track is needed");
  if (setup.partitions.empty() || setup.models.empty()) throw Error("cross-validation: nothing to evaluate");
  if (setup.fixed_split && setup.partitions.front().test.size() < 2)
    throw Error("the split has fewer than 2 test tracks: a confidence interval needs at least two");
  Evaluation evaluation;
  evaluation.setup = std::move(setup);
  const EvaluationSetup& plan = evaluation.setup;
  evaluation.ids.assign(ids.begin(), ids.end());
  evaluation.sources.assign(sources.begin(), sources.end());
  for (const track::Track& track : tracks) evaluation.frames.push_back(track.frames());
  evaluation.dim = tracks.front().dim();
  evaluation.fps = tracks.front().fps;

  // (partition, model) pairs share the cores; a model's own fit gets the cores left over, so
  // the machine is never oversubscribed.
  const std::size_t models = plan.models.size();
  const std::size_t jobs = plan.partitions.size() * models;
  const unsigned threads = plan.threads == 0 ? default_thread_count() : plan.threads;
  const auto outer = static_cast<unsigned>(std::min<std::size_t>(threads, jobs));
  dynamics::FitOptions fit = plan.fit;
  fit.threads = std::max(1u, threads / outer);
  evaluation.results.assign(plan.partitions.size(), std::vector<FoldResult>(models));
  Progress progress("evaluate (fold x model)", jobs);
  parallel_for(
      jobs,
      [&](std::size_t job) {
        const std::size_t p = job / models, k = job % models;
        const std::string_view kind = dynamics::kind_name(plan.models[k]);
        const std::string where =
            plan.fixed_split ? std::string(kind) : fmt::format("fold {}/{} ({})", p + 1, plan.partitions.size(), kind);
        const auto start = std::chrono::steady_clock::now();
        try {
          evaluation.results[p][k] =
              evaluate_fold(tracks, ids, sources, plan.partitions[p], plan.models[k], fit, plan);
        } catch (const std::exception&) {
          std::throw_with_nested(Error(where));
        }
        const std::chrono::duration<double> took = std::chrono::steady_clock::now() - start;
        const MetricValues& v = evaluation.results[p][k].values;
        info(
            "{}: trained on {} tracks, tested on {} in {:.1f} s: L1 {:.4g}, RMS {:.4g}, Linf {:.4g}, log-lik/frame "
            "{:.4g}",
            where, plan.partitions[p].train.size(), plan.partitions[p].test.size(), took.count(),
            value_of(v, Metric::l1), value_of(v, Metric::rms), value_of(v, Metric::linf),
            value_of(v, Metric::log_likelihood));
        progress.advance();
      },
      outer);

  for (std::size_t k = 0; k < models; ++k) evaluation.summary.emplace_back();
  for (const Metric metric : kMetrics) {
    const auto values = evaluation.unit_values(metric);
    const auto m = static_cast<std::size_t>(metric);
    if (values.front().size() < 2)
      throw Error(
          fmt::format("{}: defined on fewer than 2 test sequences, so no interval can be given", metric_name(metric)));
    for (std::size_t k = 0; k < models; ++k) evaluation.summary[k][m] = t_interval(values[k], kConfidence);
    for (std::size_t a = 0; a < models; ++a)
      for (std::size_t b = a + 1; b < models; ++b)
        evaluation.differences.push_back({a, b, metric, paired_t_test(values[a], values[b], kConfidence)});
  }
  if (plan.face_model) measure_mouths(tracks, evaluation);
  if (plan.discriminator) run_discriminator(tracks, evaluation);
  return evaluation;
}

void evaluate(const EvaluateOptions& options) {
  options.validate();
  const std::vector<fs::path> files = track::expand_track_paths(options.inputs);
  if (files.empty()) throw Error("no *.track.csv files in the given folders");
  if (fs::exists(options.output) && !fs::is_directory(options.output))
    throw Error("exists and is not a folder (-o names the report folder)", options.output);
  for (const fs::path& output : report_files(options.output)) ensure_not_an_input(output, files);
  const std::vector<track::Track> tracks = track::read_tracks(files, options.fps);
  std::shared_ptr<const face::AamModel> face_model;
  if (!options.face_model.empty()) {
    face_model = std::make_shared<const face::AamModel>(face::AamModel::load(options.face_model));
    for (std::size_t i = 0; i < tracks.size(); ++i)
      face::check_made_for(tracks[i], *face_model, options.face_model, files[i]);
    if (tracks.front().dim() != face_model->parameter_count())
      throw Error(fmt::format("has {} features per frame but the face model {} has {} parameters", tracks.front().dim(),
                              options.face_model.filename().string(), face_model->parameter_count()),
                  files.front());
  }
  std::vector<std::string> ids;
  for (const fs::path& file : files) ids.push_back(sequence_id(file));

  EvaluationSetup setup;
  setup.models = options.models;
  setup.fit = options.fit;
  setup.generation = options.generation;
  if (options.audio && options.fit.audio.enabled) {
    auto audio = std::make_shared<std::vector<FeatureMatrix>>(tracks.size());
    Progress progress("evaluate (audio features)", tracks.size());
    parallel_for(
        tracks.size(),
        [&](std::size_t i) {
          (*audio)[i] = options.audio->features(files[i], tracks[i]);
          progress.advance();
        },
        options.threads);
    setup.audio = std::move(audio);
    setup.audio_recipe = options.audio->recipe;
  }
  setup.discriminator = options.discriminator;
  setup.face_model = std::move(face_model);
  setup.threads = options.threads;
  if (options.split) {
    if (std::set<std::string>(ids.begin(), ids.end()).size() != ids.size())
      throw Error("two tracks have the same id (file name without .track.csv): the split cannot tell them apart",
                  *options.split);
    setup.fixed_split = true;
    setup.split_file = *options.split;
    setup.partitions.push_back(fixed_partition(ids, *options.split));
  } else {
    setup.seed = options.seed.value_or(kDefaultSeed);
    setup.partitions = k_fold_partitions(tracks.size(), options.folds.value_or(kDefaultFolds), setup.seed);
  }
  const Evaluation evaluation = cross_validate(tracks, ids, files, std::move(setup));
  write_report(evaluation, options.output, options.figures);
}

}  // namespace lipmotion::eval
