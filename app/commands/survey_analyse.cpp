// lipmotion survey analyse responses.sqlite -o REPORT_DIR: the paper's Table 1 from the answers,
// with shares judged real (Wilson intervals), sign tests, side bias and participants.
#include <memory>

#include "command.hpp"
#include "core/log.hpp"
#include "survey/report.hpp"

namespace lipmotion::cli {
namespace {

Runner setup(CLI::App& app) {
  auto options = std::make_shared<survey::AnalyseOptions>();
  auto no_figures = std::make_shared<bool>(false);
  app.add_option("database", options->database, "Response database written by survey serve")->required();
  app.add_option(
         "-o,--output", options->output,
         "Report folder (report.md, table.csv, methods.csv, participants.csv, responses.csv, report.json, figure)")
      ->required();
  app.add_flag("--complete-only", options->complete_only, "Count only participants who answered every pair");
  app.add_flag("--no-figures", *no_figures, "Write the numeric report only (no gnuplot)");
  return [=]() {
    options->figures = !*no_figures;
    const survey::Analysis analysis = survey::analyse_database(*options);
    summarise("{} answers of {} participants: {}", analysis.responses, analysis.participants.size(),
              analysis.ranking_text);
  };
}

const bool registered = register_command("survey analyse", setup);

}  // namespace
}  // namespace lipmotion::cli
