// The analysis reproduces the paper's Table 1 and its ranking from answers with those counts,
// and counts sides, undecided answers, participants and response times as defined.
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/error.hpp"
#include "survey/analysis.hpp"
#include "survey/report.hpp"

namespace lipmotion::survey {
namespace {

const std::vector<std::string> kMethods = {"real", "dpds", "slds", "brand"};

struct Row {
  std::string a;
  int prefer_a, undecided, prefer_b;
  std::string b;
};

// Table 1 of the paper (33 volunteers, each pair of methods seen 66 times).
const std::vector<Row> kTableOne = {{"brand", 5, 7, 54, "dpds"},  {"brand", 4, 7, 55, "real"},
                                    {"brand", 36, 21, 9, "slds"}, {"dpds", 29, 11, 26, "real"},
                                    {"dpds", 60, 5, 1, "slds"},   {"real", 58, 5, 3, "slds"}};

// Answers with the table's counts, A on the left in every other answer, spread over 33
// participants of 12 answers each.
std::vector<Response> table_one_responses() {
  std::vector<Response> responses;
  std::size_t serial = 0;
  for (const Row& row : kTableOne) {
    const auto add = [&](int count, bool a_chosen, bool undecided) {
      for (int k = 0; k < count; ++k, ++serial) {
        const bool a_left = serial % 2 == 0;
        Response r;
        r.participant = static_cast<std::int64_t>(serial % 33);
        r.pair = serial / 33 + 1;
        r.clip = std::to_string(serial % 7);  // any clip: the analysis pools them
        r.left_method = a_left ? row.a : row.b;
        r.right_method = a_left ? row.b : row.a;
        r.choice = undecided ? Choice::undecided : (a_chosen == a_left ? Choice::left : Choice::right);
        r.response_seconds = 1.0 + static_cast<double>(serial % 5);
        responses.push_back(r);
      }
    };
    add(row.prefer_a, true, false);
    add(row.undecided, false, true);
    add(row.prefer_b, false, false);
  }
  return responses;
}

std::vector<ParticipantRecord> complete_records(std::size_t count, std::size_t pairs) {
  std::vector<ParticipantRecord> records;
  for (std::size_t p = 0; p < count; ++p) records.push_back({static_cast<std::int64_t>(p), pairs, pairs, 0.0, 1.0});
  return records;
}

TEST(Analysis, ReproducesThePapersTableOneAndRanking) {
  const std::vector<Response> responses = table_one_responses();
  ASSERT_EQ(responses.size(), 396u);  // 33 participants x 12 pairs
  const Analysis a = analyse(kMethods, responses, complete_records(33, 12));
  EXPECT_EQ(a.responses, 396u);
  ASSERT_EQ(a.pairs.size(), 6u);
  // Rows in the test's method order; each pair's counts as in the paper, whichever way round.
  for (const Row& row : kTableOne) {
    const PairwiseCounts& p = a.pair(row.a, row.b);
    const bool same_order = p.a == row.a;
    EXPECT_EQ(p.prefer_a, static_cast<std::size_t>(same_order ? row.prefer_a : row.prefer_b)) << row.a << row.b;
    EXPECT_EQ(p.prefer_b, static_cast<std::size_t>(same_order ? row.prefer_b : row.prefer_a)) << row.a << row.b;
    EXPECT_EQ(p.undecided, static_cast<std::size_t>(row.undecided));
    EXPECT_EQ(p.total(), 66u);
  }
  EXPECT_EQ(a.pairs[0].a, "real");
  EXPECT_EQ(a.pairs[0].b, "dpds");
  EXPECT_NEAR(a.pair("brand", "dpds").p_value / 1.9067358802971057e-11, 1.0, 1e-9);
  EXPECT_NEAR(a.pair("dpds", "real").p_value, 0.7877061896700435, 1e-12);
  EXPECT_NEAR(a.pair("dpds", "real").p_holm, 0.7877061896700435, 1e-12);           // the largest: times 1
  EXPECT_NEAR(a.pair("brand", "slds").p_holm, 2.0 * 6.57466324582856e-05, 1e-12);  // largest but one

  // DPDS chosen 54 + 29 + 60 = 143 times in 198 appearances, reality 55 + 26 + 58 = 139,
  // Brand 5 + 4 + 36 = 45, SLDS 9 + 1 + 3 = 13.
  ASSERT_EQ(a.shares.size(), 4u);
  EXPECT_EQ(a.shares[0].method, "real");
  EXPECT_EQ(a.shares[0].judged_real.successes, 139u);
  EXPECT_EQ(a.shares[1].judged_real.successes, 143u);
  EXPECT_EQ(a.shares[2].judged_real.successes, 13u);
  EXPECT_EQ(a.shares[3].judged_real.successes, 45u);
  for (const MethodShare& s : a.shares) EXPECT_EQ(s.shown, 198u);
  EXPECT_EQ(a.shares[1].undecided, 7u + 11u + 5u);
  EXPECT_EQ(a.shares[1].other_chosen, 5u + 26u + 1u);
  EXPECT_NEAR(a.shares[1].judged_real.low, 0.6560570407460613, 1e-12);
  EXPECT_NEAR(a.shares[1].judged_real.high, 0.7799287102198729, 1e-12);
  // The paper: "DPDS ≈ reality ≻ Brand ≻ SLDS".
  EXPECT_EQ(a.ranking_text, "dpds ≈ real ≻ brand ≻ slds");
  EXPECT_EQ(a.ranking, (std::vector<std::string>{"dpds", "real", "brand", "slds"}));

  EXPECT_EQ(a.sides.undecided, 56u);
  EXPECT_EQ(a.sides.left + a.sides.right, 340u);
  EXPECT_EQ(a.participants.size(), 33u);
  EXPECT_DOUBLE_EQ(*a.median_response_seconds, 3.0);
}

TEST(Report, WritesTableOneRowsAndTheRanking) {
  const Analysis a = analyse(kMethods, table_one_responses(), complete_records(33, 12));
  const std::string csv = table_csv(a);
  // In the test's method order (real, dpds, slds, brand); the paper's first row reads
  // "Brand 5 7 54 DPDS", here the same pair the other way round.
  EXPECT_EQ(csv.substr(0, csv.find('\n')), "method_a,prefer_a,undecided,prefer_b,method_b,p_value,p_holm");
  EXPECT_NE(csv.find("\ndpds,54,7,5,brand,1.90674e-11,"), std::string::npos) << csv;
  EXPECT_NE(csv.find("\nreal,26,11,29,dpds,0.787706,0.787706\n"), std::string::npos) << csv;
  EXPECT_NE(csv.find("\nreal,58,5,3,slds,"), std::string::npos) << csv;
  const std::string methods = methods_csv(a);
  EXPECT_NE(methods.find("\ndpds,198,143,23,32,0.722222,0.656057,0.779929\n"), std::string::npos) << methods;
  StoreInfo info;
  info.test_id = "abc";
  info.methods = kMethods;
  const std::string md = report_markdown(a, info, "figure_judged_real.png", "");
  EXPECT_NE(md.find("| dpds | 54 | 7 | 5 | brand | 1.9e-11 |"), std::string::npos) << md;
  EXPECT_NE(md.find("**dpds ≈ real ≻ brand ≻ slds**"), std::string::npos);
  EXPECT_NE(md.find("![share judged real](figure_judged_real.png)"), std::string::npos);
  EXPECT_NE(md.find("33 participants (33 answered every pair), 396 answers"), std::string::npos) << md;
}

TEST(Analysis, CountsSidesParticipantsAndTimes) {
  // Participant 0 always picks the left video; participant 1 answers one pair and stops.
  std::vector<Response> responses;
  const std::vector<std::string> two = {"real", "dpds"};
  responses.push_back({0, 1, "c1", "real", "dpds", Choice::left, 2.0, 0.0});
  responses.push_back({0, 2, "c2", "dpds", "real", Choice::left, 4.0, 0.0});
  responses.push_back({1, 1, "c1", "dpds", "real", Choice::undecided, std::nullopt, 0.0});
  const std::vector<ParticipantRecord> records = {{0, 2, 2, 0.0, 1.0}, {1, 2, 1, 0.0, std::nullopt}};
  const Analysis a = analyse(two, responses, records);
  EXPECT_EQ(a.sides.left, 2u);
  EXPECT_EQ(a.sides.right, 0u);
  EXPECT_EQ(a.sides.undecided, 1u);
  EXPECT_DOUBLE_EQ(a.sides.p_value, 0.5);  // 2 of 2 on one side: 2 · ¼
  ASSERT_EQ(a.pairs.size(), 1u);
  EXPECT_EQ(a.pairs[0].prefer_a, 1u);
  EXPECT_EQ(a.pairs[0].prefer_b, 1u);
  EXPECT_EQ(a.pairs[0].undecided, 1u);
  ASSERT_EQ(a.participants.size(), 2u);
  EXPECT_TRUE(a.participants[0].complete());
  EXPECT_FALSE(a.participants[1].complete());
  EXPECT_DOUBLE_EQ(*a.participants[0].median_response_seconds, 3.0);
  EXPECT_FALSE(a.participants[1].median_response_seconds.has_value());
  EXPECT_EQ(a.ranking_text, "real ≈ dpds");  // a tie keeps the test's order

  const Analysis complete = analyse(two, responses, records, true);
  EXPECT_EQ(complete.responses, 2u);
  EXPECT_EQ(complete.excluded_responses, 1u);
  EXPECT_EQ(complete.participants.size(), 1u);
  EXPECT_EQ(complete.pairs[0].undecided, 0u);
}

TEST(Analysis, NoAnswersGiveEmptyCountsAndAForeignMethodIsAnError) {
  const Analysis empty = analyse(kMethods, {}, {});
  EXPECT_EQ(empty.responses, 0u);
  EXPECT_EQ(empty.pairs.size(), 6u);
  EXPECT_EQ(empty.shares[0].judged_real.high, 1.0);
  EXPECT_FALSE(empty.median_response_seconds.has_value());
  const std::vector<Response> foreign = {{0, 1, "c", "real", "wavenet", Choice::left, 1.0, 0.0}};
  EXPECT_THROW(analyse(kMethods, foreign, {}), Error);
}

}  // namespace
}  // namespace lipmotion::survey
