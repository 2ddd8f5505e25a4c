// `survey analyse`: the response database read and the analysis written into REPORT_DIR:
//   report.md          the paper's Table 1 with the tests, shares judged real, side bias,
//                      participants, response times (docs/SURVEY.md tells how to read it)
//   table.csv          method_a,prefer_a,undecided,prefer_b,method_b,p_value,p_holm
//   methods.csv        method,shown,judged_real,undecided,other_chosen,proportion_real,ci_low,ci_high
//   participants.csv   participant,pairs,answered,left,right,undecided,median_response_s
//   responses.csv      every answer: participant,pair,clip,left_method,right_method,choice,
//                      chosen_method,response_s,answered_at (ISO 8601, UTC)
//   report.json        all of the above
//   figure_judged_real.{png|svg,gp,dat}  the share judged real per method with its interval
// Every file is written complete in a staging folder first, then renamed into place.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "survey/analysis.hpp"

namespace lipmotion::survey {

struct AnalyseOptions {
  std::filesystem::path database;
  std::filesystem::path output;  // the report folder
  bool complete_only = false;    // count only participants who answered every pair
  bool figures = true;
  void validate() const;
};

nlohmann::json report_json(const Analysis& analysis, const StoreInfo& info);
std::string table_csv(const Analysis& analysis);
std::string methods_csv(const Analysis& analysis);
std::string participants_csv(const Analysis& analysis);
std::string responses_csv(std::span<const Response> responses);
std::string report_markdown(const Analysis& analysis, const StoreInfo& info, const std::string& figure,
                            const std::string& figure_problem);

// Reads the database (read-only: a running server may keep writing) and writes the report.
// When gnuplot is missing or fails, the numeric report is still written and then an Error says
// why the figure is missing.
Analysis analyse_database(const AnalyseOptions& options);

}  // namespace lipmotion::survey
