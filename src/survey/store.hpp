// The responses of a forced-choice test in one SQLite database (WAL journal, one transaction per
// change, so a crash or Ctrl-C loses at most the answer being written and never corrupts the
// rest). Tables:
//   meta(key, value)          format, version, test_id, methods (JSON), seed, created_at
//   participants(ordinal, token, started_at, finished_at, user_agent)
//   trials(participant, pair, clip, left_method, right_method, left_video, right_video, shown_at)
//   responses(participant, pair, choice, response_ms, answered_at)
// A participant's whole design is stored when the session starts: the analysis needs nothing but
// this file, and a restarted server resumes every session where it stopped. Times are Unix
// seconds (UTC); response_ms runs from the first time the pair's page was served to the answer.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "survey/design.hpp"

struct sqlite3;

namespace lipmotion::survey {

struct Survey;

enum class Choice { left, right, undecided };
std::string_view choice_name(Choice choice);
std::optional<Choice> parse_choice(std::string_view name);

struct StoredTrial {
  Trial trial;
  std::string left_video, right_video;  // the videos' opaque ids
};

struct Session {
  std::int64_t ordinal = 0;  // 0-based, in order of arrival
  std::string token;         // the participant's secret id in their URLs
  std::vector<StoredTrial> trials;
  std::size_t answered = 0;  // the next pair to answer is answered + 1
  bool finished() const { return answered >= trials.size(); }
};

// One answered pair, as the analysis reads it.
struct Response {
  std::int64_t participant = 0;
  std::size_t pair = 0;
  std::string clip, left_method, right_method;
  Choice choice = Choice::undecided;
  std::optional<double> response_seconds;  // unknown when the answer came without the page
  double answered_at = 0.0;
};

struct ParticipantRecord {
  std::int64_t ordinal = 0;
  std::size_t pairs = 0, answered = 0;
  double started_at = 0.0;
  std::optional<double> finished_at;
};

enum class AnswerOutcome { recorded, unknown_participant, already_answered, out_of_order };

struct StoreInfo {
  std::string test_id;
  std::vector<std::string> methods;
  std::uint64_t seed = 0;
  double created_at = 0.0;
};

class ResponseStore {
 public:
  // For a server: opens the database, or creates it (and its tables) when missing or empty.
  // Error naming the file when it is not SQLite, is another program's database, or holds the
  // responses of another test.
  static ResponseStore open_for_test(const std::filesystem::path& file, const Survey& survey, double now);
  // For the analysis: read-only; Error naming the file when it is missing, not SQLite, or not a
  // lipmotion response database.
  static ResponseStore open_read_only(const std::filesystem::path& file);

  ResponseStore(ResponseStore&&) noexcept;
  ResponseStore& operator=(ResponseStore&&) noexcept;
  ~ResponseStore();

  const StoreInfo& info() const { return info_; }
  const std::filesystem::path& file() const { return file_; }

  // A new participant: `design(ordinal)` gives their trials, stored with them in one transaction.
  Session start_session(const std::function<std::vector<StoredTrial>(std::int64_t ordinal)>& design,
                        std::string_view user_agent, double now);
  std::optional<Session> find_session(std::string_view token) const;
  // Notes when a pair's page was first served (later views keep the first time).
  void mark_shown(std::int64_t ordinal, std::size_t pair, double now);
  // Records the answer to `pair` (1-based) when it is the participant's next one.
  AnswerOutcome record_answer(std::string_view token, std::size_t pair, Choice choice, double now);

  std::vector<Response> responses() const;
  std::vector<ParticipantRecord> participants() const;

 private:
  ResponseStore(std::filesystem::path file, sqlite3* db);
  void read_info();

  std::filesystem::path file_;
  sqlite3* db_ = nullptr;
  StoreInfo info_;
  std::unique_ptr<std::mutex> mutex_;  // one connection, shared by the server's threads
};

}  // namespace lipmotion::survey
