#include "survey/report.hpp"

#include <algorithm>
#include <ctime>
#include <system_error>

#include <fmt/chrono.h>
#include <fmt/format.h>
#include <fmt/ranges.h>

#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/gnuplot.hpp"
#include "core/log.hpp"

namespace lipmotion::survey {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr const char* kFigureStem = "figure_judged_real";

std::string format_p(double p) { return p < 1e-4 ? fmt::format("{:.1e}", p) : fmt::format("{:.4f}", p); }

std::string utc_time(double unix_seconds) {
  const std::time_t whole = static_cast<std::time_t>(unix_seconds);
  std::tm utc{};
  gmtime_r(&whole, &utc);
  return fmt::format("{:%Y-%m-%dT%H:%M:%SZ}", utc);
}

std::string optional_seconds(const std::optional<double>& seconds) {
  return seconds ? fmt::format("{:.3f}", *seconds) : std::string();
}

std::string chosen_method(const Response& r) {
  switch (r.choice) {
    case Choice::left:
      return r.left_method;
    case Choice::right:
      return r.right_method;
    case Choice::undecided:
      break;
  }
  return {};
}

std::size_t complete_participants(const Analysis& a) {
  return static_cast<std::size_t>(std::count_if(a.participants.begin(), a.participants.end(),
                                                [](const ParticipantSummary& p) { return p.complete(); }));
}

std::string figure_data(const Analysis& a) {
  std::string data = "# method share_judged_real wilson_low wilson_high\n";
  for (const MethodShare& s : a.shares)
    data += fmt::format("{} {:.6f} {:.6f} {:.6f}\n", s.method, s.judged_real.proportion, s.judged_real.low,
                        s.judged_real.high);
  return data;
}

std::string figure_script(const std::string& terminal, std::size_t methods) {
  return fmt::format(
      "# The share of its appearances in which each method's video was chosen as the real one, with\n"
      "# Wilson's 95 % interval. Restyle freely and redraw with: gnuplot {stem}.gp\n"
      "set terminal {terminal} size 640,420 noenhanced\n"
      "set output '{stem}.{extension}'\n"
      "set title \"Chosen as the real video (share of appearances, 95% Wilson interval)\"\n"
      "set ylabel \"share judged real\"\n"
      "set yrange [0:1]\n"
      "set xrange [-0.6:{right}]\n"
      "set boxwidth 0.6\n"
      "set style fill solid 0.6 border -1\n"
      "set grid ytics\n"
      "set key off\n"
      "plot '{stem}.dat' using 0:2:xtic(1) with boxes linecolor rgb '#4477aa', \\\n"
      "     '' using 0:2:3:4 with yerrorbars linecolor rgb 'black' pointtype 7 pointsize 0.5\n",
      fmt::arg("stem", kFigureStem), fmt::arg("terminal", terminal),
      fmt::arg("right", static_cast<double>(methods) - 0.4), fmt::arg("extension", image_extension(terminal)));
}

}  // namespace

void AnalyseOptions::validate() const {
  if (database.empty()) throw UsageError("survey analyse needs the response database");
  if (output.empty()) throw UsageError("survey analyse needs a report folder (-o DIR)");
}

json report_json(const Analysis& a, const StoreInfo& info) {
  json pairs = json::array();
  for (const PairwiseCounts& p : a.pairs)
    pairs.push_back({{"method_a", p.a},
                     {"prefer_a", p.prefer_a},
                     {"undecided", p.undecided},
                     {"prefer_b", p.prefer_b},
                     {"method_b", p.b},
                     {"p_value", p.p_value},
                     {"p_holm", p.p_holm}});
  json shares = json::array();
  for (const MethodShare& s : a.shares)
    shares.push_back({{"method", s.method},
                      {"shown", s.shown},
                      {"judged_real", s.judged_real.successes},
                      {"undecided", s.undecided},
                      {"other_chosen", s.other_chosen},
                      {"proportion_real", s.judged_real.proportion},
                      {"ci_low", s.judged_real.low},
                      {"ci_high", s.judged_real.high}});
  json people = json::array();
  for (const ParticipantSummary& p : a.participants) {
    json row = {{"participant", p.ordinal}, {"pairs", p.pairs}, {"answered", p.answered},
                {"left", p.left},           {"right", p.right}, {"undecided", p.undecided}};
    row["median_response_s"] = p.median_response_seconds ? json(*p.median_response_seconds) : json(nullptr);
    people.push_back(row);
  }
  return {{"format", "lipmotion-survey-analysis"},
          {"version", 1},
          {"test_id", info.test_id},
          {"methods", a.methods},
          {"complete_only", a.complete_only},
          {"responses", a.responses},
          {"excluded_responses", a.excluded_responses},
          {"pairs", pairs},
          {"shares", shares},
          {"confidence", 0.95},
          {"significance", kSignificance},
          {"ranking", a.ranking},
          {"ranking_text", a.ranking_text},
          {"sides",
           {{"left", a.sides.left},
            {"right", a.sides.right},
            {"undecided", a.sides.undecided},
            {"p_value", a.sides.p_value}}},
          {"participants", people},
          {"median_response_s", a.median_response_seconds ? json(*a.median_response_seconds) : json(nullptr)}};
}

std::string table_csv(const Analysis& a) {
  std::string csv = "method_a,prefer_a,undecided,prefer_b,method_b,p_value,p_holm\n";
  for (const PairwiseCounts& p : a.pairs)
    csv += fmt::format("{},{},{},{},{},{:.6g},{:.6g}\n", p.a, p.prefer_a, p.undecided, p.prefer_b, p.b, p.p_value,
                       p.p_holm);
  return csv;
}

std::string methods_csv(const Analysis& a) {
  std::string csv = "method,shown,judged_real,undecided,other_chosen,proportion_real,ci_low,ci_high\n";
  for (const MethodShare& s : a.shares)
    csv += fmt::format("{},{},{},{},{},{:.6f},{:.6f},{:.6f}\n", s.method, s.shown, s.judged_real.successes, s.undecided,
                       s.other_chosen, s.judged_real.proportion, s.judged_real.low, s.judged_real.high);
  return csv;
}

std::string participants_csv(const Analysis& a) {
  std::string csv = "participant,pairs,answered,left,right,undecided,median_response_s\n";
  for (const ParticipantSummary& p : a.participants)
    csv += fmt::format("{},{},{},{},{},{},{}\n", p.ordinal, p.pairs, p.answered, p.left, p.right, p.undecided,
                       optional_seconds(p.median_response_seconds));
  return csv;
}

std::string responses_csv(std::span<const Response> responses) {
  std::string csv = "participant,pair,clip,left_method,right_method,choice,chosen_method,response_s,answered_at\n";
  for (const Response& r : responses)
    csv += fmt::format("{},{},{},{},{},{},{},{},{}\n", r.participant, r.pair, r.clip, r.left_method, r.right_method,
                       choice_name(r.choice), chosen_method(r), optional_seconds(r.response_seconds),
                       utc_time(r.answered_at));
  return csv;
}

std::string report_markdown(const Analysis& a, const StoreInfo& info, const std::string& figure,
                            const std::string& figure_problem) {
  std::string md = "# Forced-choice test: which video is real?\n\n";
  md += fmt::format(
      "Test `{}` (methods {}; started {}). {} participants ({} answered every pair), {} answers counted{}.\n\n",
      info.test_id, fmt::join(a.methods, ", "), utc_time(info.created_at), a.participants.size(),
      complete_participants(a), a.responses,
      a.complete_only
          ? fmt::format(" (only complete sessions: {} answers of incomplete ones left out)", a.excluded_responses)
          : std::string());
  md += "## Judged real, pair by pair (the paper's Table 1)\n\n";
  md +=
      "Each row pools both sides (A left and A right). The sign test asks whether A and B are chosen equally\n"
      "often, on the decided answers only (two-sided, exact binomial); Holm's adjustment is over all rows.\n\n";
  md += "| A | prefer A | undecided | prefer B | B | p (sign test) | p (Holm) |\n|---|---:|---:|---:|---|---:|---:|\n";
  for (const PairwiseCounts& p : a.pairs)
    md += fmt::format("| {} | {} | {} | {} | {} | {} | {} |\n", p.a, p.prefer_a, p.undecided, p.prefer_b, p.b,
                      format_p(p.p_value), format_p(p.p_holm));
  md += fmt::format(
      "\nRanking: **{}** (by the share judged real below; `≻` where the two neighbours' sign test rejects at {:.0f} %\n"
      "after Holm's adjustment, `≈` where it does not).\n\n",
      a.ranking_text, 100.0 * kSignificance);
  md += "## Share of appearances judged real\n\n";
  md +=
      "| method | shown | judged real | undecided | other chosen | share | 95 % interval (Wilson) |\n"
      "|---|---:|---:|---:|---:|---:|---|\n";
  for (const MethodShare& s : a.shares)
    md += fmt::format("| {} | {} | {} | {} | {} | {:.3f} | [{:.3f}, {:.3f}] |\n", s.method, s.shown,
                      s.judged_real.successes, s.undecided, s.other_chosen, s.judged_real.proportion, s.judged_real.low,
                      s.judged_real.high);
  md +=
      "\nA participant's answers are not independent of each other: read the intervals as descriptive when\n"
      "participants disagree a lot (compare participants.csv).\n\n";
  if (!figure.empty()) md += fmt::format("![share judged real]({})\n\n", figure);
  if (!figure_problem.empty()) md += fmt::format("(No figure: {}.)\n\n", figure_problem);
  md += "## Side bias\n\n";
  md += fmt::format(
      "Left chosen {}, right chosen {}, undecided {}: two-sided sign test p = {}. Each participant sees every\n"
      "pair once on each side, so a side bias inflates no method; it only adds noise.\n\n",
      a.sides.left, a.sides.right, a.sides.undecided, format_p(a.sides.p_value));
  md +=
      "## Participants\n\n| participant | answered | left | right | undecided | median response (s) |\n"
      "|---:|---:|---:|---:|---:|---:|\n";
  for (const ParticipantSummary& p : a.participants)
    md += fmt::format("| {} | {} of {} | {} | {} | {} | {} |\n", p.ordinal, p.answered, p.pairs, p.left, p.right,
                      p.undecided, optional_seconds(p.median_response_seconds));
  md += fmt::format(
      "\nMedian response time over all answers: {} s. The server measures it, from the first time a pair's page\n"
      "was served to the answer: it includes loading and watching the videos.\n",
      a.median_response_seconds ? fmt::format("{:.2f}", *a.median_response_seconds) : std::string("(none)"));
  return md;
}

Analysis analyse_database(const AnalyseOptions& options) {
  options.validate();
  const ResponseStore store = ResponseStore::open_read_only(options.database);
  const std::vector<Response> responses = store.responses();
  const std::vector<ParticipantRecord> participants = store.participants();
  const Analysis analysis = analyse(store.info().methods, responses, participants, options.complete_only);
  if (analysis.responses == 0) warn("{}: no answers to analyse yet", options.database.string());

  ensure_directory(options.output);
  const std::vector<std::string> names = {"report.json",
                                          "table.csv",
                                          "methods.csv",
                                          "participants.csv",
                                          "responses.csv",
                                          "report.md",
                                          std::string(kFigureStem) + ".dat",
                                          std::string(kFigureStem) + ".gp",
                                          std::string(kFigureStem) + ".png",
                                          std::string(kFigureStem) + ".svg"};
  for (const std::string& name : names) ensure_not_an_input(options.output / name, {options.database});

  const StagingFolder staging(options.output);
  std::vector<std::string> written;
  const auto put = [&](const std::string& name, const std::string& text) {
    write_text_atomically(staging.path() / name, text);
    written.push_back(name);
  };
  put("report.json", report_json(analysis, store.info()).dump(1) + "\n");
  put("table.csv", table_csv(analysis));
  put("methods.csv", methods_csv(analysis));
  put("participants.csv", participants_csv(analysis));
  put("responses.csv", responses_csv(responses));
  std::string figure, problem;
  if (options.figures) {
    try {
      const std::string terminal = image_terminal(staging.path());
      put(std::string(kFigureStem) + ".dat", figure_data(analysis));
      put(std::string(kFigureStem) + ".gp", figure_script(terminal, analysis.methods.size()));
      run_gnuplot(staging.path(), {std::string(kFigureStem) + ".gp"});
      figure = std::string(kFigureStem) + "." + image_extension(terminal);
      if (!fs::exists(staging.path() / figure)) throw Error("gnuplot wrote no " + figure);
      written.push_back(figure);
    } catch (const Error& error) {
      problem = error.what();
      figure.clear();
    }
  }
  put("report.md", report_markdown(analysis, store.info(), figure, problem));
  // A figure of an earlier run would contradict the new numbers.
  std::error_code ignored;
  for (const std::string extension : {".png", ".svg"})
    if (figure != std::string(kFigureStem) + extension) fs::remove(options.output / (kFigureStem + extension), ignored);
  for (const std::string& name : written) {
    std::error_code error;
    fs::rename(staging.path() / name, options.output / name, error);
    if (error) throw Error("cannot move the report file into place: " + error.message(), options.output / name);
  }
  if (!problem.empty()) throw Error("the numeric report was written, but not the figure: " + problem, options.output);
  return analysis;
}

}  // namespace lipmotion::survey
