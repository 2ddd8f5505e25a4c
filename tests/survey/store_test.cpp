// The response store: sessions and answers survive a round trip through the SQLite file, bad
// answers are refused with the right outcome, and files that are not this test's database are
// refused with a clear error.
#include <sqlite3.h>

#include <fstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.hpp"
#include "core/text.hpp"
#include "error_text.hpp"
#include "support/test_support.hpp"
#include "survey/pool.hpp"
#include "survey/store.hpp"

namespace lipmotion::survey {
namespace {
namespace fs = std::filesystem;
using ::testing::HasSubstr;

class StoreTest : public lipmotion::testing::TempDirTest {
 protected:
  Survey survey_ = [] {
    Survey s;
    s.test_id = "0123456789abcdef";
    s.seed = 5;
    s.methods = {"real", "dpds", "brand"};
    s.clips = {"c1", "c2"};
    return s;
  }();

  static std::vector<StoredTrial> design(std::int64_t ordinal) {
    const std::vector<std::string> methods = {"real", "dpds", "brand"}, clips = {"c1", "c2"};
    std::vector<StoredTrial> trials;
    for (Trial& t : make_design(methods, clips, participant_seed(5, static_cast<std::uint64_t>(ordinal))))
      trials.push_back({t, "v-" + t.clip + "-" + t.left_method, "v-" + t.clip + "-" + t.right_method});
    return trials;
  }
};

TEST_F(StoreTest, SessionsAndAnswersRoundTrip) {
  const fs::path db = temp("responses.sqlite");
  std::string first_token;
  {
    ResponseStore store = ResponseStore::open_for_test(db, survey_, 1000.0);
    EXPECT_EQ(store.info().test_id, survey_.test_id);
    EXPECT_EQ(store.info().methods, survey_.methods);
    const Session first = store.start_session(design, "agent/1", 1000.0);
    const Session second = store.start_session(design, "agent/2", 1001.0);
    EXPECT_EQ(first.ordinal, 0);
    EXPECT_EQ(second.ordinal, 1);
    EXPECT_NE(first.token, second.token);
    ASSERT_EQ(first.trials.size(), 6u);
    first_token = first.token;

    store.mark_shown(0, 1, 1010.0);
    store.mark_shown(0, 1, 1020.0);  // a reload keeps the first time
    EXPECT_EQ(store.record_answer(first.token, 1, Choice::left, 1012.5), AnswerOutcome::recorded);
    EXPECT_EQ(store.record_answer(first.token, 1, Choice::right, 1013.0), AnswerOutcome::already_answered);
    EXPECT_EQ(store.record_answer(first.token, 3, Choice::right, 1013.0), AnswerOutcome::out_of_order);
    EXPECT_EQ(store.record_answer(first.token, 0, Choice::right, 1013.0), AnswerOutcome::out_of_order);
    EXPECT_EQ(store.record_answer(first.token, 99, Choice::right, 1013.0), AnswerOutcome::out_of_order);
    EXPECT_EQ(store.record_answer(std::string(32, 'f'), 1, Choice::right, 1013.0), AnswerOutcome::unknown_participant);
    for (std::size_t pair = 2; pair <= 6; ++pair)
      EXPECT_EQ(store.record_answer(first.token, pair, Choice::undecided, 1100.0), AnswerOutcome::recorded);
    EXPECT_EQ(store.record_answer(first.token, 6, Choice::left, 1101.0), AnswerOutcome::already_answered);
    EXPECT_EQ(store.record_answer(second.token, 1, Choice::right, 1200.0), AnswerOutcome::recorded);
  }
  // Reopened by a restarted server: the sessions are where they were.
  {
    ResponseStore store = ResponseStore::open_for_test(db, survey_, 2000.0);
    const std::optional<Session> first = store.find_session(first_token);
    ASSERT_TRUE(first.has_value());
    EXPECT_TRUE(first->finished());
    EXPECT_EQ(first->trials.size(), 6u);
    const std::vector<StoredTrial> expected = design(0);
    for (std::size_t k = 0; k < 6; ++k) {
      EXPECT_EQ(first->trials[k].trial.clip, expected[k].trial.clip);
      EXPECT_EQ(first->trials[k].trial.left_method, expected[k].trial.left_method);
      EXPECT_EQ(first->trials[k].right_video, expected[k].right_video);
    }
    EXPECT_FALSE(store.find_session("nobody").has_value());
  }
  const ResponseStore reader = ResponseStore::open_read_only(db);
  const std::vector<Response> responses = reader.responses();
  ASSERT_EQ(responses.size(), 7u);
  const std::vector<StoredTrial> expected = design(0);
  EXPECT_EQ(responses[0].participant, 0);
  EXPECT_EQ(responses[0].pair, 1u);
  EXPECT_EQ(responses[0].clip, expected[0].trial.clip);
  EXPECT_EQ(responses[0].left_method, expected[0].trial.left_method);
  EXPECT_EQ(responses[0].right_method, expected[0].trial.right_method);
  EXPECT_EQ(responses[0].choice, Choice::left);
  ASSERT_TRUE(responses[0].response_seconds.has_value());
  EXPECT_DOUBLE_EQ(*responses[0].response_seconds, 2.5);    // from the first showing, 1010, to 1012.5
  EXPECT_FALSE(responses[1].response_seconds.has_value());  // answered without the page
  EXPECT_DOUBLE_EQ(responses[0].answered_at, 1012.5);
  EXPECT_EQ(responses[6].participant, 1);
  EXPECT_EQ(responses[6].choice, Choice::right);
  const std::vector<ParticipantRecord> people = reader.participants();
  ASSERT_EQ(people.size(), 2u);
  EXPECT_EQ(people[0].answered, 6u);
  EXPECT_EQ(people[0].pairs, 6u);
  EXPECT_TRUE(people[0].finished_at.has_value());
  EXPECT_EQ(people[1].answered, 1u);
  EXPECT_FALSE(people[1].finished_at.has_value());
}

TEST_F(StoreTest, AnotherTestsDatabaseIsRefused) {
  const fs::path db = temp("responses.sqlite");
  { ResponseStore::open_for_test(db, survey_, 0.0); }
  Survey other = survey_;
  other.test_id = "fedcba9876543210";
  EXPECT_THAT(error_text([&] { ResponseStore::open_for_test(db, other, 0.0); }), HasSubstr("another test"));
}

TEST_F(StoreTest, NonDatabasesAreRefusedClearly) {
  const fs::path text = temp("notes.sqlite");
  std::ofstream(text) << "these are not responses, just text that is long enough to hold a header\n";
  EXPECT_THAT(error_text([&] { ResponseStore::open_read_only(text); }), HasSubstr("not an SQLite database"));
  EXPECT_THAT(error_text([&] { ResponseStore::open_for_test(text, survey_, 0.0); }),
              HasSubstr("not an SQLite database"));
  EXPECT_EQ(lipmotion::read_file(text).substr(0, 5), "these");  // untouched

  // A real SQLite database of some other program.
  const fs::path foreign = temp("foreign.sqlite");
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(foreign.c_str(), &db), SQLITE_OK);
  ASSERT_EQ(
      sqlite3_exec(db, "CREATE TABLE songs(title TEXT); INSERT INTO songs VALUES ('x')", nullptr, nullptr, nullptr),
      SQLITE_OK);
  sqlite3_close(db);
  EXPECT_THAT(error_text([&] { ResponseStore::open_read_only(foreign); }),
              HasSubstr("not a lipmotion survey response database"));
  EXPECT_THAT(error_text([&] { ResponseStore::open_for_test(foreign, survey_, 0.0); }),
              HasSubstr("not a lipmotion survey response database"));

  EXPECT_THAT(error_text([&] { ResponseStore::open_read_only(temp("missing.sqlite")); }),
              HasSubstr("no such response database"));
  const fs::path empty = temp("empty.sqlite");
  std::ofstream{empty};
  EXPECT_THAT(error_text([&] { ResponseStore::open_read_only(empty); }), HasSubstr("empty"));
  // A truncated database: the header survives, the pages do not.
  const fs::path good = temp("good.sqlite");
  {
    ResponseStore store = ResponseStore::open_for_test(good, survey_, 0.0);
    store.start_session(design, "a", 0.0);
  }
  const std::string bytes = lipmotion::read_file(good);
  const fs::path cut = temp("cut.sqlite");
  std::ofstream(cut, std::ios::binary) << bytes.substr(0, 1500);
  EXPECT_THROW(ResponseStore::open_read_only(cut), Error);
}

TEST(Choice, NamesRoundTrip) {
  for (const Choice c : {Choice::left, Choice::right, Choice::undecided}) EXPECT_EQ(parse_choice(choice_name(c)), c);
  EXPECT_FALSE(parse_choice("Left").has_value());
  EXPECT_FALSE(parse_choice("").has_value());
}

}  // namespace
}  // namespace lipmotion::survey
