#include "survey/store.hpp"

#include <sqlite3.h>

#include <algorithm>
#include <cmath>
#include <utility>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/error.hpp"
#include "survey/pool.hpp"

namespace lipmotion::survey {
namespace fs = std::filesystem;

namespace {

constexpr const char* kFormat = "lipmotion-survey-responses";
constexpr int kVersion = 1;
constexpr int kBusyTimeoutMs = 5000;  // an analysis reading while the server writes waits, not fails

constexpr const char* kSchema = R"sql(
CREATE TABLE meta(key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE participants(
  ordinal INTEGER PRIMARY KEY,
  token TEXT NOT NULL UNIQUE,
  started_at REAL NOT NULL,
  finished_at REAL,
  user_agent TEXT NOT NULL);
CREATE TABLE trials(
  participant INTEGER NOT NULL REFERENCES participants(ordinal),
  pair INTEGER NOT NULL CHECK(pair >= 1),
  clip TEXT NOT NULL,
  left_method TEXT NOT NULL,
  right_method TEXT NOT NULL CHECK(right_method <> left_method),
  left_video TEXT NOT NULL,
  right_video TEXT NOT NULL,
  shown_at REAL,
  PRIMARY KEY(participant, pair));
CREATE TABLE responses(
  participant INTEGER NOT NULL,
  pair INTEGER NOT NULL,
  choice TEXT NOT NULL CHECK(choice IN ('left', 'right', 'undecided')),
  response_ms INTEGER,
  answered_at REAL NOT NULL,
  PRIMARY KEY(participant, pair),
  FOREIGN KEY(participant, pair) REFERENCES trials(participant, pair));
)sql";

class Statement {
 public:
  Statement(sqlite3* db, const char* sql, const fs::path& file) : db_(db), file_(file) {
    if (sqlite3_prepare_v2(db, sql, -1, &statement_, nullptr) != SQLITE_OK) fail();
  }
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;
  ~Statement() { sqlite3_finalize(statement_); }

  Statement& bind(int index, std::int64_t value) {
    check(sqlite3_bind_int64(statement_, index, value));
    return *this;
  }
  Statement& bind(int index, double value) {
    check(sqlite3_bind_double(statement_, index, value));
    return *this;
  }
  Statement& bind(int index, std::string_view value) {
    check(sqlite3_bind_text(statement_, index, value.data(), static_cast<int>(value.size()), SQLITE_TRANSIENT));
    return *this;
  }
  Statement& bind_null(int index) {
    check(sqlite3_bind_null(statement_, index));
    return *this;
  }
  // True while there is a row to read; false when done.
  bool step() {
    const int status = sqlite3_step(statement_);
    if (status == SQLITE_ROW) return true;
    if (status == SQLITE_DONE) return false;
    fail();
  }
  void run() {
    while (step()) {
    }
  }
  // Every row, each made by `read` from this statement.
  template <typename Read>
  auto rows(Read read) {
    std::vector<decltype(read(*this))> all;
    while (step()) all.push_back(read(*this));
    return all;
  }
  std::int64_t integer(int column) const { return sqlite3_column_int64(statement_, column); }
  double real(int column) const { return sqlite3_column_double(statement_, column); }
  bool is_null(int column) const { return sqlite3_column_type(statement_, column) == SQLITE_NULL; }
  std::string text(int column) const {
    const auto* chars = reinterpret_cast<const char*>(sqlite3_column_text(statement_, column));
    return chars ? std::string(chars, static_cast<std::size_t>(sqlite3_column_bytes(statement_, column)))
                 : std::string();
  }

 private:
  void check(int status) {
    if (status != SQLITE_OK) fail();
  }
  [[noreturn]] void fail() const { throw Error(std::string("SQLite: ") + sqlite3_errmsg(db_), file_); }

  sqlite3* db_;
  const fs::path& file_;
  sqlite3_stmt* statement_ = nullptr;
};

void execute(sqlite3* db, const char* sql, const fs::path& file) {
  char* message = nullptr;
  if (sqlite3_exec(db, sql, nullptr, nullptr, &message) != SQLITE_OK) {
    const std::string text = message ? message : sqlite3_errmsg(db);
    sqlite3_free(message);
    throw Error("SQLite: " + text, file);
  }
}

// BEGIN IMMEDIATE takes the write lock at once, so the checks made inside hold until COMMIT.
class Transaction {
 public:
  Transaction(sqlite3* db, const fs::path& file) : db_(db), file_(file) { execute(db, "BEGIN IMMEDIATE", file); }
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  ~Transaction() {
    if (!done_) sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
  }
  void commit() {
    execute(db_, "COMMIT", file_);
    done_ = true;
  }

 private:
  sqlite3* db_;
  const fs::path& file_;
  bool done_ = false;
};

sqlite3* open_database(const fs::path& file, int flags) {
  sqlite3* db = nullptr;
  const int status = sqlite3_open_v2(file.c_str(), &db, flags | SQLITE_OPEN_FULLMUTEX, nullptr);
  if (status != SQLITE_OK) {
    const std::string message = db ? sqlite3_errmsg(db) : sqlite3_errstr(status);
    sqlite3_close(db);
    throw Error("cannot open the response database: " + message, file);
  }
  sqlite3_busy_timeout(db, kBusyTimeoutMs);
  sqlite3_extended_result_codes(db, 1);
  return db;
}

// A query of one integer (a count, a maximum).
std::int64_t single_integer(sqlite3* db, const fs::path& file, const char* sql) {
  Statement query(db, sql, file);
  if (!query.step()) throw Error(std::string("SQLite returned no row for ") + sql, file);
  return query.integer(0);
}

std::int64_t table_count(sqlite3* db, const fs::path& file) {
  try {
    return single_integer(db, file, "SELECT count(*) FROM sqlite_master");
  } catch (const Error&) {
    // SQLite reads the header only now: a text file or a damaged database fails here.
    throw Error(std::string("not an SQLite database, or a damaged one (SQLite: ") + sqlite3_errmsg(db) + ")", file);
  }
}

std::vector<StoredTrial> read_trials(sqlite3* db, const fs::path& file, std::int64_t ordinal) {
  Statement select(db,
                   "SELECT pair, clip, left_method, right_method, left_video, right_video FROM trials "
                   "WHERE participant = ?1 ORDER BY pair",
                   file);
  select.bind(1, ordinal);
  return select.rows([](const Statement& row) {
    return StoredTrial{
        {static_cast<std::size_t>(row.integer(0)), row.text(1), row.text(2), row.text(3)}, row.text(4), row.text(5)};
  });
}

std::size_t answered_count(sqlite3* db, const fs::path& file, std::int64_t ordinal) {
  Statement count(db, "SELECT count(*) FROM responses WHERE participant = ?1", file);
  count.bind(1, ordinal);
  count.step();
  return static_cast<std::size_t>(count.integer(0));
}

std::optional<std::int64_t> ordinal_of(sqlite3* db, const fs::path& file, std::string_view token) {
  Statement select(db, "SELECT ordinal FROM participants WHERE token = ?1", file);
  select.bind(1, token);
  if (!select.step()) return std::nullopt;
  return select.integer(0);
}

}  // namespace

std::string_view choice_name(Choice choice) {
  switch (choice) {
    case Choice::left:
      return "left";
    case Choice::right:
      return "right";
    case Choice::undecided:
      return "undecided";
  }
  return "undecided";
}

std::optional<Choice> parse_choice(std::string_view name) {
  for (const Choice choice : {Choice::left, Choice::right, Choice::undecided})
    if (choice_name(choice) == name) return choice;
  return std::nullopt;
}

ResponseStore::ResponseStore(fs::path file, sqlite3* db)
    : file_(std::move(file)), db_(db), mutex_(std::make_unique<std::mutex>()) {}

ResponseStore::ResponseStore(ResponseStore&& other) noexcept
    : file_(std::move(other.file_)),
      db_(std::exchange(other.db_, nullptr)),
      info_(std::move(other.info_)),
      mutex_(std::move(other.mutex_)) {}

ResponseStore& ResponseStore::operator=(ResponseStore&& other) noexcept {
  if (this != &other) {
    sqlite3_close(db_);
    file_ = std::move(other.file_);
    db_ = std::exchange(other.db_, nullptr);
    info_ = std::move(other.info_);
    mutex_ = std::move(other.mutex_);
  }
  return *this;
}

ResponseStore::~ResponseStore() { sqlite3_close(db_); }

void ResponseStore::read_info() {
  std::string format, version, methods, seed, created;
  try {
    Statement select(db_, "SELECT key, value FROM meta", file_);
    while (select.step()) {
      const std::string key = select.text(0);
      if (key == "format") format = select.text(1);
      if (key == "version") version = select.text(1);
      if (key == "test_id") info_.test_id = select.text(1);
      if (key == "methods") methods = select.text(1);
      if (key == "seed") seed = select.text(1);
      if (key == "created_at") created = select.text(1);
    }
  } catch (const Error&) {
    std::throw_with_nested(Error("not a lipmotion survey response database (made by lipmotion survey serve)", file_));
  }
  if (format != kFormat)
    throw Error("not a lipmotion survey response database (made by lipmotion survey serve)", file_);
  if (version != std::to_string(kVersion))
    throw Error(fmt::format("response database version {} (this lipmotion reads {})", version, kVersion), file_);
  try {
    info_.methods = nlohmann::json::parse(methods).get<std::vector<std::string>>();
    info_.seed = std::stoull(seed);
    info_.created_at = std::stod(created);
  } catch (const std::exception&) {
    throw Error("a damaged response database (its meta table is unreadable)", file_);
  }
}

ResponseStore ResponseStore::open_for_test(const fs::path& file, const Survey& survey, double now) {
  ResponseStore store(file, open_database(file, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE));
  // Another program's database, or another test's, is refused before anything in it changes.
  const bool fresh = table_count(store.db_, file) == 0;
  if (!fresh) {
    store.read_info();
    if (store.info_.test_id != survey.test_id)
      throw Error(fmt::format("holds the responses to another test (test id {}; this test is {}): use a new database",
                              store.info_.test_id, survey.test_id),
                  file);
  }
  // WAL: readers (an analysis) never block the server, and each commit is one append.
  {
    Statement journal(store.db_, "PRAGMA journal_mode=WAL", file);
    if (!journal.step() || journal.text(0) != "wal") throw Error("SQLite could not switch to its WAL journal", file);
  }
  execute(store.db_, "PRAGMA synchronous=FULL; PRAGMA foreign_keys=ON", file);
  if (fresh) {
    Transaction transaction(store.db_, file);
    execute(store.db_, kSchema, file);
    const std::vector<std::pair<std::string, std::string>> meta = {{"format", kFormat},
                                                                   {"version", std::to_string(kVersion)},
                                                                   {"test_id", survey.test_id},
                                                                   {"methods", nlohmann::json(survey.methods).dump()},
                                                                   {"seed", std::to_string(survey.seed)},
                                                                   {"created_at", fmt::format("{:.3f}", now)}};
    for (const auto& [key, value] : meta) {
      Statement row(store.db_, "INSERT INTO meta(key, value) VALUES (?1, ?2)", file);
      row.bind(1, key).bind(2, value).run();
    }
    transaction.commit();
    store.read_info();
  }
  return store;
}

ResponseStore ResponseStore::open_read_only(const fs::path& file) {
  std::error_code error;
  if (!fs::is_regular_file(file, error)) throw Error("no such response database", file);
  ResponseStore store(file, open_database(file, SQLITE_OPEN_READONLY));
  if (table_count(store.db_, file) == 0) throw Error("not a lipmotion survey response database (it is empty)", file);
  store.read_info();
  return store;
}

Session ResponseStore::start_session(const std::function<std::vector<StoredTrial>(std::int64_t)>& design,
                                     std::string_view user_agent, double now) {
  const std::lock_guard lock(*mutex_);
  Transaction transaction(db_, file_);
  Session session;
  session.ordinal = single_integer(db_, file_, "SELECT coalesce(max(ordinal) + 1, 0) FROM participants");
  session.token = random_token();
  session.trials = design(session.ordinal);
  Statement participant(db_, "INSERT INTO participants(ordinal, token, started_at, user_agent) VALUES (?1, ?2, ?3, ?4)",
                        file_);
  participant.bind(1, session.ordinal).bind(2, session.token).bind(3, now).bind(4, user_agent).run();
  for (const StoredTrial& t : session.trials) {
    Statement trial(db_,
                    "INSERT INTO trials(participant, pair, clip, left_method, right_method, left_video, right_video) "
                    "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)",
                    file_);
    trial.bind(1, session.ordinal)
        .bind(2, static_cast<std::int64_t>(t.trial.pair))
        .bind(3, t.trial.clip)
        .bind(4, t.trial.left_method)
        .bind(5, t.trial.right_method)
        .bind(6, t.left_video)
        .bind(7, t.right_video)
        .run();
  }
  transaction.commit();
  return session;
}

std::optional<Session> ResponseStore::find_session(std::string_view token) const {
  const std::lock_guard lock(*mutex_);
  const std::optional<std::int64_t> ordinal = ordinal_of(db_, file_, token);
  if (!ordinal) return std::nullopt;
  Session session;
  session.ordinal = *ordinal;
  session.token = std::string(token);
  session.trials = read_trials(db_, file_, session.ordinal);
  session.answered = answered_count(db_, file_, session.ordinal);
  return session;
}

void ResponseStore::mark_shown(std::int64_t ordinal, std::size_t pair, double now) {
  const std::lock_guard lock(*mutex_);
  Statement update(db_, "UPDATE trials SET shown_at = ?1 WHERE participant = ?2 AND pair = ?3 AND shown_at IS NULL",
                   file_);
  update.bind(1, now).bind(2, ordinal).bind(3, static_cast<std::int64_t>(pair)).run();
}

AnswerOutcome ResponseStore::record_answer(std::string_view token, std::size_t pair, Choice choice, double now) {
  const std::lock_guard lock(*mutex_);
  Transaction transaction(db_, file_);
  const std::optional<std::int64_t> ordinal = ordinal_of(db_, file_, token);
  if (!ordinal) return AnswerOutcome::unknown_participant;
  const std::size_t answered = answered_count(db_, file_, *ordinal);
  std::optional<double> shown_at;
  std::size_t pairs = 0;
  {
    Statement trial(db_,
                    "SELECT shown_at, (SELECT count(*) FROM trials WHERE participant = ?1) FROM trials "
                    "WHERE participant = ?1 AND pair = ?2",
                    file_);
    trial.bind(1, *ordinal).bind(2, static_cast<std::int64_t>(pair));
    if (!trial.step()) return AnswerOutcome::out_of_order;  // no such pair in the session
    if (!trial.is_null(0)) shown_at = trial.real(0);
    pairs = static_cast<std::size_t>(trial.integer(1));
  }
  if (pair <= answered) return AnswerOutcome::already_answered;
  if (pair != answered + 1) return AnswerOutcome::out_of_order;
  Statement insert(
      db_, "INSERT INTO responses(participant, pair, choice, response_ms, answered_at) VALUES (?1, ?2, ?3, ?4, ?5)",
      file_);
  insert.bind(1, *ordinal).bind(2, static_cast<std::int64_t>(pair)).bind(3, choice_name(choice)).bind(5, now);
  if (shown_at)
    insert.bind(4, static_cast<std::int64_t>(std::llround(1000.0 * std::max(0.0, now - *shown_at))));
  else
    insert.bind_null(4);
  insert.run();
  if (pair == pairs) {
    Statement finish(db_, "UPDATE participants SET finished_at = ?1 WHERE ordinal = ?2", file_);
    finish.bind(1, now).bind(2, *ordinal).run();
  }
  transaction.commit();
  return AnswerOutcome::recorded;
}

std::vector<Response> ResponseStore::responses() const {
  const std::lock_guard lock(*mutex_);
  constexpr const char* kSelect =
      "SELECT r.participant, r.pair, t.clip, t.left_method, t.right_method, r.choice, r.response_ms, r.answered_at "
      "FROM responses r JOIN trials t ON t.participant = r.participant AND t.pair = r.pair "
      "ORDER BY r.participant, r.pair";
  return Statement(db_, kSelect, file_).rows([this](const Statement& row) {
    const std::optional<Choice> choice = parse_choice(row.text(5));
    if (!choice) throw Error("a damaged response database (an unknown choice '" + row.text(5) + "')", file_);
    Response response{row.integer(0), static_cast<std::size_t>(row.integer(1)),
                      row.text(2),    row.text(3),
                      row.text(4),    *choice,
                      std::nullopt,   row.real(7)};
    if (!row.is_null(6)) response.response_seconds = static_cast<double>(row.integer(6)) / 1000.0;
    return response;
  });
}

std::vector<ParticipantRecord> ResponseStore::participants() const {
  const std::lock_guard lock(*mutex_);
  constexpr const char* kSelect =
      "SELECT p.ordinal, (SELECT count(*) FROM trials t WHERE t.participant = p.ordinal), "
      "(SELECT count(*) FROM responses r WHERE r.participant = p.ordinal), p.started_at, p.finished_at "
      "FROM participants p ORDER BY p.ordinal";
  return Statement(db_, kSelect, file_).rows([](const Statement& row) {
    ParticipantRecord record{row.integer(0), static_cast<std::size_t>(row.integer(1)),
                             static_cast<std::size_t>(row.integer(2)), row.real(3), std::nullopt};
    if (!row.is_null(4)) record.finished_at = row.real(4);
    return record;
  });
}

}  // namespace lipmotion::survey
