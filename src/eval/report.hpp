// The evaluation report in REPORT_DIR (docs/EVALUATION.md tells how to read it):
//   report.json      everything: design, options, every fold's and sequence's scores, summary,
//                    paired differences, the definitions of the measures
//   summary.csv      model,metric,mean,ci_low,ci_high
//   differences.csv  model_a,model_b,metric,mean_difference,ci_low,ci_high,p_value,significant
//   report.md        the same as readable tables
//   figure_METRIC.{png|svg,gp,dat}  a bar chart per measure with 95 % error bars, like the
//                    paper's Figure 4, with the gnuplot script and data that drew it
// Every file is first written complete into a staging folder inside REPORT_DIR, then renamed
// into place: each file is replaced atomically, and none is replaced before all are ready.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "eval/evaluation.hpp"

namespace lipmotion::eval {

nlohmann::json report_json(const Evaluation& evaluation);
std::string summary_csv(const Evaluation& evaluation);
std::string differences_csv(const Evaluation& evaluation);
// `figures`: the image files drawn (shown in the report); `figure_problem`: why figures that
// were asked for are missing (empty when none was asked for or all were drawn).
std::string report_markdown(const Evaluation& evaluation, const std::vector<std::string>& figures,
                            const std::string& figure_problem);

// Every path write_report may write in `dir` (to check that none is an input).
std::vector<std::filesystem::path> report_files(const std::filesystem::path& dir);

// Writes the report into `dir` (created when missing). When figures were asked for and gnuplot
// is missing or fails, the numeric report (and the figures' scripts and data) is still written,
// and then an Error says why the figures are missing.
void write_report(const Evaluation& evaluation, const std::filesystem::path& dir, bool figures);

}  // namespace lipmotion::eval
