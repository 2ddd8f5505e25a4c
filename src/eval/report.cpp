#include "eval/report.hpp"

#include <algorithm>
#include <cmath>
#include <system_error>

#include <fmt/format.h>

#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/gnuplot.hpp"

namespace lipmotion::eval {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr std::array<std::string_view, 4> kNumericFiles = {"report.json", "summary.csv", "differences.csv",
                                                           "report.md"};
constexpr std::array<std::string_view, 2> kImageExtensions = {"png", "svg"};

std::string model_name(const Evaluation& e, std::size_t k) {
  return std::string(dynamics::kind_name(e.setup.models[k]));
}

json metrics_json(const MetricValues& values) {
  json out = json::object();
  for (const Metric metric : kMetrics) out[std::string(metric_name(metric))] = value_of(values, metric);
  return out;
}

std::size_t frames_of(const Evaluation& e, const std::vector<std::size_t>& sequences) {
  std::size_t frames = 0;
  for (const std::size_t s : sequences) frames += e.frames[s];
  return frames;
}

std::string number(double value) { return fmt::format("{:.4g}", value); }

std::string interval_text(const Interval& interval) {
  return fmt::format("{} [{}, {}]", number(interval.mean), number(interval.low), number(interval.high));
}

bool has_brand(const Evaluation& e) {
  return std::find(e.setup.models.begin(), e.setup.models.end(), dynamics::ModelKind::brand) != e.setup.models.end();
}

std::string design_text(const Evaluation& e) {
  std::size_t total_frames = 0;
  for (const std::size_t f : e.frames) total_frames += f;
  std::string text = fmt::format("{} sequences ({} frames at {} fps, {} features per frame). ", e.ids.size(),
                                 total_frames, e.fps.to_string(), e.dim);
  if (e.setup.fixed_split) {
    const Partition& p = e.setup.partitions.front();
    text += fmt::format(
        "Fixed split from {}: {} training and {} test sequences. The intervals are over the {} test "
        "sequences (Student t, {} degrees of freedom), each scored on its own frames.",
        e.setup.split_file ? e.setup.split_file->string() : std::string("the given split"), p.train.size(),
        p.test.size(), p.test.size(), p.test.size() - 1);
  } else {
    const auto by_test_size = [](const Partition& a, const Partition& b) { return a.test.size() < b.test.size(); };
    const auto [smallest, largest] =
        std::minmax_element(e.setup.partitions.begin(), e.setup.partitions.end(), by_test_size);
    text += fmt::format(
        "{}-fold cross-validation split by sequences (shuffled with seed {}; test sets of {} to {} "
        "sequences); each fold's models are trained on the other folds. The intervals are over the {} "
        "fold values (Student t, {} degrees of freedom), each fold scored on all frames of its test set.",
        e.setup.partitions.size(), e.setup.seed, smallest->test.size(), largest->test.size(), e.setup.partitions.size(),
        e.setup.partitions.size() - 1);
  }
  return text;
}

// A bar per model with its 95 % interval, as one of the paper's Figure 4 plots.
std::string figure_data(const Evaluation& e, Metric metric) {
  std::string out =
      fmt::format("# {}: mean over the {} with the {:.0f}% confidence interval\n# model mean ci_low ci_high\n",
                  metric_title(metric), e.unit_name(), 100.0 * kConfidence);
  for (std::size_t k = 0; k < e.setup.models.size(); ++k) {
    const Interval& i = e.summary[k][static_cast<std::size_t>(metric)];
    out += fmt::format("{} {} {} {}\n", model_name(e, k), i.mean, i.low, i.high);
  }
  return out;
}

std::string figure_script(const Evaluation& e, Metric metric, const std::string& terminal) {
  const std::string name(metric_name(metric));
  const std::string image = "figure_" + name + "." + image_extension(terminal);
  std::string title = fmt::format("{} (mean over {} {}, {:.0f}% CI)", metric_title(metric), e.summary.front()[0].n,
                                  e.unit_name(), 100.0 * kConfidence);
  if (metric == Metric::log_likelihood && has_brand(e)) title += "\\nbrand: density over [y, dy], not comparable";
  std::string script = fmt::format(
      "# {title}: one bar per model with its confidence interval.\n"
      "# Restyle freely and redraw with: gnuplot figure_{name}.gp\n"
      "set terminal {terminal} size 720,480 noenhanced\n"
      "set output '{image}'\n"
      "set title \"{title}\"\n"
      "set ylabel \"{label}\"\n"
      "set style data histogram\n"
      "set style histogram errorbars gap 1 lw 1.5\n"
      "set style fill solid 0.6 border -1\n"
      "set boxwidth 0.8\n"
      "set xtics nomirror\n"
      "set grid ytics\n"
      "set key off\n",
      fmt::arg("title", title), fmt::arg("name", name), fmt::arg("terminal", terminal), fmt::arg("image", image),
      fmt::arg("label", metric_title(metric)));
  switch (metric) {
    case Metric::l1:
    case Metric::rms:
    case Metric::linf:
      script += "set yrange [0:*]\n";
      break;
    case Metric::velocity_ratio:
    case Metric::acceleration_ratio:
      script +=
          "set yrange [0:*]\n# 1: the generated face moves as much as the real one\n"
          "set arrow from graph 0, first 1 to graph 1, first 1 nohead dashtype 2\n";
      break;
    case Metric::log_likelihood:
    case Metric::correlation:
      break;
  }
  script += fmt::format("plot 'figure_{}.dat' using 2:3:4:xtic(1) linecolor rgb '#4477aa'\n", name);
  return script;
}

}  // namespace

json report_json(const Evaluation& e) {
  json out;
  out["format"] = "lipmotion-evaluation";
  out["version"] = 2;  // 2 added discriminator.MODEL.by_measure (docs/FORMATS.md)
  json design = {{"method", e.setup.fixed_split ? "fixed split" : "k-fold"},
                 {"partitions", e.setup.partitions.size()},
                 {"units", e.unit_name()},
                 {"confidence", kConfidence}};
  if (e.setup.fixed_split) {
    design["split"] = e.setup.split_file ? e.setup.split_file->string() : std::string();
  } else {
    design["folds"] = e.setup.partitions.size();
    design["seed"] = e.setup.seed;
  }
  out["design"] = design;
  out["models"] = json::array();
  for (std::size_t k = 0; k < e.setup.models.size(); ++k) out["models"].push_back(model_name(e, k));
  out["fit"] = e.setup.fit.to_json();
  out["audio_conditioned"] = e.setup.audio != nullptr;
  std::size_t total_frames = 0;
  for (const std::size_t f : e.frames) total_frames += f;
  out["data"] = {{"sequences", e.ids.size()}, {"frames", total_frames}, {"dim", e.dim}, {"fps", e.fps.to_string()}};
  out["sequences"] = json::array();
  for (std::size_t s = 0; s < e.ids.size(); ++s) {
    json sequence = {{"id", e.ids[s]}, {"frames", e.frames[s]}};
    if (s < e.sources.size()) sequence["source"] = e.sources[s].string();
    out["sequences"].push_back(sequence);
  }
  out["metrics"] = json::array();
  for (const Metric metric : kMetrics)
    out["metrics"].push_back({{"name", metric_name(metric)},
                              {"title", metric_title(metric)},
                              {"better", metric_goal(metric)},
                              {"definition", metric_definition(metric)}});
  out["folds"] = json::array();
  for (std::size_t p = 0; p < e.setup.partitions.size(); ++p) {
    const Partition& partition = e.setup.partitions[p];
    json fold = {{"fold", p + 1},
                 {"train_sequences", partition.train.size()},
                 {"train_frames", frames_of(e, partition.train)},
                 {"test_sequences", partition.test.size()},
                 {"test_frames", frames_of(e, partition.test)}};
    fold["test"] = json::array();
    for (const std::size_t s : partition.test) fold["test"].push_back(e.ids[s]);
    json models = json::object();
    for (std::size_t k = 0; k < e.setup.models.size(); ++k) {
      const FoldResult& r = e.results[p][k];
      json model = metrics_json(r.values);
      model["feature_correlations"] = std::vector<double>(r.feature_correlations.begin(), r.feature_correlations.end());
      model["backed_off_test_frames"] = r.backed_off_frames;
      model["sequences"] = json::array();
      for (std::size_t i = 0; i < partition.test.size(); ++i) {
        json sequence = metrics_json(r.sequences[i]);
        sequence["id"] = e.ids[partition.test[i]];
        model["sequences"].push_back(sequence);
      }
      models[model_name(e, k)] = model;
    }
    fold["models"] = models;
    out["folds"].push_back(fold);
  }
  json summary = json::object();
  for (std::size_t k = 0; k < e.setup.models.size(); ++k) {
    json model = json::object();
    for (const Metric metric : kMetrics) {
      const Interval& i = e.summary[k][static_cast<std::size_t>(metric)];
      model[std::string(metric_name(metric))] = {
          {"mean", i.mean}, {"sd", i.sd}, {"n", i.n}, {"ci_low", i.low}, {"ci_high", i.high}};
    }
    summary[model_name(e, k)] = model;
  }
  out["summary"] = summary;
  if (!e.discriminator.empty()) {
    json discriminator = json::object();
    const auto auc = [](const DiscriminatorResult& r) {
      return json{{"auc", r.auc.mean},
                  {"ci_low", r.auc.low},
                  {"ci_high", r.auc.high},
                  {"folds", r.auc.n},
                  {"windows", r.windows}};
    };
    for (std::size_t k = 0; k < e.setup.models.size(); ++k) {
      json by_measure = json::object();
      for (std::size_t m = 0; m < e.discriminator[k].by_measure.size(); ++m)
        by_measure[std::string(window_measure_name(kWindowMeasures.at(m)))] = auc(e.discriminator[k].by_measure[m]);
      discriminator[model_name(e, k)] = {{"all_features", auc(e.discriminator[k].all_features)},
                                         {"first_feature", auc(e.discriminator[k].first_feature)},
                                         {"by_measure", by_measure}};
    }
    out["discriminator"] = discriminator;
  } else if (!e.discriminator_problem.empty()) {
    out["discriminator"] = {{"not_run", e.discriminator_problem}};
  }
  if (e.real_mouth) {
    const auto opening = [](const MouthOpening& m) {
      json by_kind = json::object();
      for (const MouthFrame kind : kMouthFrames) {
        const auto k = static_cast<std::size_t>(kind);
        by_kind[std::string(mouth_frame_name(kind))] = {
            {"mean", std::isfinite(m.mean[k]) ? json(m.mean[k]) : json(nullptr)}, {"frames", m.frames[k]}};
      }
      return by_kind;
    };
    json mouth = {{"real", opening(*e.real_mouth)}};
    for (std::size_t k = 0; k < e.setup.models.size(); ++k) mouth[model_name(e, k)] = opening(e.generated_mouth[k]);
    out["mouth_opening"] = mouth;
  }
  out["differences"] = json::array();
  for (const ModelDifference& d : e.differences)
    out["differences"].push_back({{"model_a", model_name(e, d.a)},
                                  {"model_b", model_name(e, d.b)},
                                  {"metric", metric_name(d.metric)},
                                  {"mean_difference", d.test.difference.mean},
                                  {"ci_low", d.test.difference.low},
                                  {"ci_high", d.test.difference.high},
                                  {"p_value", d.test.p_value},
                                  {"significant", d.test.significant}});
  return out;
}

std::string summary_csv(const Evaluation& e) {
  std::string out = "model,metric,mean,ci_low,ci_high\n";
  for (std::size_t k = 0; k < e.setup.models.size(); ++k)
    for (const Metric metric : kMetrics) {
      const Interval& i = e.summary[k][static_cast<std::size_t>(metric)];
      out += fmt::format("{},{},{},{},{}\n", model_name(e, k), metric_name(metric), i.mean, i.low, i.high);
    }
  return out;
}

std::string differences_csv(const Evaluation& e) {
  std::string out = "model_a,model_b,metric,mean_difference,ci_low,ci_high,p_value,significant\n";
  for (const ModelDifference& d : e.differences)
    out += fmt::format("{},{},{},{},{},{},{},{}\n", model_name(e, d.a), model_name(e, d.b), metric_name(d.metric),
                       d.test.difference.mean, d.test.difference.low, d.test.difference.high, d.test.p_value,
                       d.test.significant ? "yes" : "no");
  return out;
}

namespace {

std::string discriminator_markdown(const Evaluation& e) {
  std::string md = "## Real or generated: a discriminator\n\n";
  if (e.discriminator.empty()) {
    if (e.discriminator_problem.empty()) return {};
    return md + "Not run: " + e.discriminator_problem + ".\n\n";
  }
  md +=
      "How easily logistic regression on one-second windows (the log RMS velocity, acceleration, deviation and three "
      "modulation-band powers of each feature) tells each model's test tracks from the real ones, cross-validated by "
      "sequence: the ROC AUC over 5 folds [95% interval]. 0.5: indistinguishable; 1: always told apart.\n\n"
      "| model | all features | the first feature |\n|---|---|---|\n";
  for (std::size_t k = 0; k < e.setup.models.size(); ++k)
    md += fmt::format("| {} | {} | {} |\n", model_name(e, k), interval_text(e.discriminator[k].all_features.auc),
                      interval_text(e.discriminator[k].first_feature.auc));
  md +=
      "\nWhat gives each model away: the same classifier on all features through one window measure at a time (the "
      "AUC over the folds).\n\n| model |";
  for (const WindowMeasure measure : kWindowMeasures) md += fmt::format(" {} |", window_measure_name(measure));
  md += "\n|---|";
  for (std::size_t m = 0; m < kWindowMeasures.size(); ++m) md += "---|";
  md += "\n";
  for (std::size_t k = 0; k < e.setup.models.size(); ++k) {
    md += fmt::format("| {} |", model_name(e, k));
    for (const DiscriminatorResult& r : e.discriminator[k].by_measure) md += fmt::format(" {:.3f} |", r.auc.mean);
    md += "\n";
  }
  return md + "\n";
}

std::string mouth_markdown(const Evaluation& e) {
  if (!e.real_mouth) return {};
  const auto cell = [](double value) { return std::isfinite(value) ? fmt::format("{:.3f}", value) : std::string("–"); };
  std::string md =
      "## Mouth opening\n\nThe inner lips' gap over the outer eye-corner distance, in the face model's landmarks, "
      "mean over the test frames of open vowels (AA AE AH AO AW AY), bilabials (P B M) and silence; in brackets, "
      "over the real tracks' value.\n\n| tracks | open vowels | bilabials | silence |\n|---|---|---|---|\n";
  md += fmt::format("| real | {} | {} | {} |\n", cell(e.real_mouth->of(MouthFrame::open_vowel)),
                    cell(e.real_mouth->of(MouthFrame::bilabial)), cell(e.real_mouth->of(MouthFrame::silence)));
  for (std::size_t k = 0; k < e.setup.models.size(); ++k) {
    md += fmt::format("| {} |", model_name(e, k));
    for (const MouthFrame kind : kMouthFrames) {
      const double value = e.generated_mouth[k].of(kind), real = e.real_mouth->of(kind);
      const std::string ratio = std::isfinite(value) && real > 0 ? fmt::format(" ({:.2f})", value / real) : "";
      md += fmt::format(" {}{} |", cell(value), ratio);
    }
    md += "\n";
  }
  return md + "\n";
}

}  // namespace

std::string report_markdown(const Evaluation& e, const std::vector<std::string>& figures,
                            const std::string& figure_problem) {
  const std::size_t models = e.setup.models.size();
  std::string md = "# Evaluation of the dynamical models\n\n" + design_text(e) + "\n\n";
  md += fmt::format("## Summary: mean over the {} [{:.0f}% confidence interval of the true value]\n\n", e.unit_name(),
                    100.0 * kConfidence);
  md += "| model |";
  for (const Metric metric : kMetrics) md += fmt::format(" {} |", metric_title(metric));
  md += "\n|---|";
  for (std::size_t m = 0; m < kMetricCount; ++m) md += "---|";
  md += "\n";
  for (std::size_t k = 0; k < models; ++k) {
    md += fmt::format("| {} |", model_name(e, k));
    for (const Metric metric : kMetrics)
      md += fmt::format(" {} |", interval_text(e.summary[k][static_cast<std::size_t>(metric)]));
    md += "\n";
  }
  md += "| *better* |";
  for (const Metric metric : kMetrics) md += fmt::format(" *{}* |", metric_goal(metric));
  md += "\n\n";
  if (has_brand(e))
    md +=
        "brand's log-likelihood is a density over [y, Δy], twice the features: it cannot be compared with the "
        "others' (as the paper notes).\n\n";

  md += discriminator_markdown(e);
  md += mouth_markdown(e);
  md += fmt::format("## Differences between models (a − b, paired by {})\n\n",
                    e.setup.fixed_split ? "test sequence" : "fold");
  md += fmt::format(
      "Significant: the {:.0f}% interval of the mean difference excludes 0 (two-sided paired t-test, "
      "p < {:.2g}).\n\n",
      100.0 * kConfidence, 1.0 - kConfidence);
  md += "| measure | a − b | mean difference | interval | p | significant |\n|---|---|---|---|---|---|\n";
  for (const ModelDifference& d : e.differences)
    md += fmt::format("| {} | {} − {} | {} | [{}, {}] | {:.3g} | {} |\n", metric_title(d.metric), model_name(e, d.a),
                      model_name(e, d.b), number(d.test.difference.mean), number(d.test.difference.low),
                      number(d.test.difference.high), d.test.p_value, d.test.significant ? "**yes**" : "no");
  md += "\n";

  if (!figures.empty() || !figure_problem.empty()) {
    md += "## Figures\n\n";
    if (!figure_problem.empty())
      md += "The figures were not drawn: " + figure_problem +
            ". Their gnuplot scripts and data are here (`figure_*.gp`, `figure_*.dat`): run `gnuplot figure_l1.gp` in "
            "this folder to draw one.\n\n";
    for (const std::string& figure : figures) md += fmt::format("![{}]({})\n", figure, figure);
    if (!figures.empty()) md += "\n";
  }

  md += "## Measures\n\n";
  for (const Metric metric : kMetrics)
    md += fmt::format("- **{}** (`{}`, {} is better): {}.\n", metric_title(metric), metric_name(metric),
                      metric_goal(metric), metric_definition(metric));
  md += "\n";

  md += e.setup.fixed_split ? "## The test set\n\n" : "## Per fold\n\n";
  md +=
      "| fold | test sequences | test frames | model | L1 | RMS | L-infinity | log-lik/frame | velocity ratio | "
      "backed-off test frames |\n|---|---|---|---|---|---|---|---|---|---|\n";
  for (std::size_t p = 0; p < e.setup.partitions.size(); ++p) {
    const Partition& partition = e.setup.partitions[p];
    for (std::size_t k = 0; k < models; ++k) {
      const FoldResult& r = e.results[p][k];
      md += fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n", p + 1, partition.test.size(),
                        frames_of(e, partition.test), model_name(e, k), number(value_of(r.values, Metric::l1)),
                        number(value_of(r.values, Metric::rms)), number(value_of(r.values, Metric::linf)),
                        number(value_of(r.values, Metric::log_likelihood)),
                        number(value_of(r.values, Metric::velocity_ratio)), r.backed_off_frames);
    }
  }
  return md;
}

std::vector<fs::path> report_files(const fs::path& dir) {
  std::vector<fs::path> files;
  for (const std::string_view name : kNumericFiles) files.push_back(dir / name);
  for (const Metric metric : kMetrics) {
    const std::string stem = "figure_" + std::string(metric_name(metric));
    files.push_back(dir / (stem + ".gp"));
    files.push_back(dir / (stem + ".dat"));
    for (const std::string_view extension : kImageExtensions)
      files.push_back(dir / (stem + "." + std::string(extension)));
  }
  return files;
}

void write_report(const Evaluation& e, const fs::path& dir, bool figures) {
  ensure_directory(dir);
  const StagingFolder staging(dir);
  std::vector<std::string> written;
  const auto put = [&](const std::string& name, const std::string& text) {
    try {
      write_text_atomically(staging.path() / name, text);
    } catch (const Error& error) {
      // The staging folder is an implementation detail: name the file the user asked for.
      const std::string message = error.what(), prefix = error.file().string() + ": ";
      throw Error(message.starts_with(prefix) ? message.substr(prefix.size()) : message, dir / name);
    }
    written.push_back(name);
  };
  put("report.json", report_json(e).dump(1) + "\n");
  put("summary.csv", summary_csv(e));
  put("differences.csv", differences_csv(e));

  std::vector<std::string> images;
  std::string problem;
  if (figures) {
    std::string terminal = "pngcairo";
    try {
      terminal = image_terminal(staging.path());
    } catch (const Error& error) {
      problem = error.what();
    }
    for (const Metric metric : kMetrics) {
      const std::string stem = "figure_" + std::string(metric_name(metric));
      put(stem + ".dat", figure_data(e, metric));
      put(stem + ".gp", figure_script(e, metric, terminal));
      if (!problem.empty()) continue;
      try {
        run_gnuplot(staging.path(), {stem + ".gp"});
      } catch (const Error& error) {
        problem = fmt::format("{} (on {}.gp)", error.what(), stem);
        continue;
      }
      const std::string image = stem + "." + image_extension(terminal);
      if (!fs::exists(staging.path() / image)) {
        problem = fmt::format("gnuplot wrote no {} (on {}.gp)", image, stem);
        continue;
      }
      images.push_back(image);
      written.push_back(image);
    }
    if (!problem.empty()) {
      for (const std::string& image : images) written.erase(std::find(written.begin(), written.end(), image));
      images.clear();
    }
  }
  put("report.md", report_markdown(e, images, problem));

  // Images of an earlier run that this one did not draw would contradict the new numbers.
  std::error_code ignored;
  for (const fs::path& file : report_files(dir))
    if (file.extension() == ".png" || file.extension() == ".svg")
      if (std::find(written.begin(), written.end(), file.filename().string()) == written.end())
        fs::remove(file, ignored);
  for (const std::string& name : written) {
    std::error_code error;
    fs::rename(staging.path() / name, dir / name, error);
    if (error) throw Error("cannot move the report file into place: " + error.message(), dir / name);
  }
  if (!problem.empty()) throw Error("the numeric report was written, but not the figures: " + problem, dir);
}

}  // namespace lipmotion::eval
