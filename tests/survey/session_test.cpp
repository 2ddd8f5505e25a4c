// The test as a participant meets it: `lipmotion survey serve` runs in the background on a tiny
// pool (one short video rendered from the embedded data by `aam render`, copied for two clips
// and four methods), a cpp-httplib client goes through whole sessions and through bad requests,
// the server is stopped with SIGTERM and restarted, and `survey analyse` counts the answers.
// A headless Chromium, when installed, loads a pair page.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>

#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <httplib.h>
#include <nlohmann/json.hpp>

#include "core/text.hpp"
#include "support/child_process.hpp"
#include "support/test_support.hpp"

namespace lipmotion::testing {
namespace {
namespace fs = std::filesystem;
using namespace std::chrono_literals;
using ::testing::HasSubstr;
using ::testing::Not;

const std::vector<std::string> kMethods = {"real", "dpds", "slds", "brand"};
const std::vector<std::string> kClips = {"bbie9s", "bgwu8p"};
constexpr const char* kForm = "application/x-www-form-urlencoded";

std::vector<std::string> lines_of(const fs::path& file) {
  std::vector<std::string> lines;
  const std::string text = read_file(file);
  for (const std::string_view line : split(text, '\n'))
    if (!line.empty()) lines.emplace_back(line);
  return lines;
}

// Sends raw bytes to the server and returns its first response line.
std::string raw_exchange(int port, const std::string& bytes) {
  const int sock = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(static_cast<std::uint16_t>(port));
  inet_pton(AF_INET, "127.0.0.1", &address.sin_addr);
  timeval timeout{5, 0};
  setsockopt(sock, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
  std::string reply;
  if (connect(sock, reinterpret_cast<sockaddr*>(&address), sizeof address) == 0 &&
      send(sock, bytes.data(), bytes.size(), MSG_NOSIGNAL) == static_cast<ssize_t>(bytes.size())) {
    char buffer[512];
    const ssize_t got = recv(sock, buffer, sizeof buffer, 0);
    if (got > 0) reply.assign(buffer, static_cast<std::size_t>(got));
  }
  close(sock);
  return reply.substr(0, reply.find("\r\n"));
}

class SurveySession : public TempDirTest {
 protected:
  static inline fs::path pool_;
  static inline std::string pool_problem_;

  // One video of ten frames with sound, made once for the whole suite.
  static void SetUpTestSuite() {
    pool_ = fs::temp_directory_path() / ("lipmotion-survey-pool-" + std::to_string(getpid()));
    fs::create_directories(pool_);
    const fs::path track = pool_ / "short.track.csv";
    {
      std::ofstream out(track);
      int rows = 0;
      const std::string text = read_file(sample_dir() / "tracks" / "bbie9s.track.csv");
      for (const std::string_view line : split(text, '\n')) {
        out << line << '\n';
        const bool data = !line.empty() && line.front() >= '0' && line.front() <= '9';
        if (data && ++rows == 10) break;
      }
    }
    const fs::path video = pool_ / "short.mp4";
    const CliResult render = run_cli({"--quiet", "aam", "render", track.string(), "--aam",
                                      (testing::shipped_model_file("face.aam")).string(), "--audio",
                                      sample_video("bbie9s").string(), "-o", video.string()});
    if (render.exit_code != 0) {
      pool_problem_ = "aam render failed: " + render.err;
      return;
    }
    for (const std::string& clip : kClips)
      for (const std::string& method : kMethods) fs::copy_file(video, pool_ / (clip + "." + method + ".mp4"));
    fs::remove(video);
    fs::remove(track);
  }
  static void TearDownTestSuite() {
    std::error_code ignored;
    fs::remove_all(pool_, ignored);
  }

  void SetUp() override {
    TempDirTest::SetUp();
    ASSERT_TRUE(pool_problem_.empty()) << pool_problem_;
    test_file_ = temp("survey.json");
    const CliResult prepared = run_cli({"survey", "prepare", pool_.string(), "-o", test_file_.string(), "--seed", "11",
                                        "--methods", "real,dpds,slds,brand"});
    ASSERT_EQ(prepared.exit_code, 0) << prepared.err;
    ASSERT_THAT(prepared.out, HasSubstr("4 methods (real, dpds, slds, brand), 2 clips, 8 videos; 12 pairs"));
  }

  // Starts the server on a free port; returns its port (0 when it did not start).
  int start_server(std::unique_ptr<ChildProcess>& server, const fs::path& db) {
    server = std::make_unique<ChildProcess>(
        std::vector<std::string>{LIPMOTION_BINARY, "survey", "serve", test_file_.string(), "--db", db.string(),
                                 "--port", "0"},
        temp("serve.err").string());
    return server->read_server_port(20s);
  }

  // POST /start: the new participant's token, from the redirect to their first pair.
  static std::string start_session(httplib::Client& client) {
    const httplib::Result started = client.Post("/start", "", kForm);
    if (!started || started->status != 303) return {};
    std::smatch match;
    const std::string location = started->get_header_value("Location");
    if (!std::regex_match(location, match, std::regex("/p/([0-9a-f]{32})/1"))) return {};
    return match[1].str();
  }

  static std::string choice_for(std::size_t pair) {
    return pair % 3 == 0 ? "undecided" : pair % 2 == 1 ? "left" : "right";
  }

  fs::path test_file_;
};

TEST_F(SurveySession, WholeSessionsRecordedBlindThenAnalysed) {
  const fs::path db = temp("responses.sqlite");
  std::unique_ptr<ChildProcess> server;
  const int port = start_server(server, db);
  ASSERT_GT(port, 0) << read_file(temp("serve.err"));
  httplib::Client client("127.0.0.1", port);
  client.set_read_timeout(10, 0);

  const httplib::Result home = client.Get("/");
  ASSERT_TRUE(home);
  EXPECT_EQ(home->status, 200);
  EXPECT_THAT(home->body, HasSubstr("either <strong>real</strong> or <strong>artificial</strong>"));
  EXPECT_THAT(home->body, HasSubstr("action=\"/start\""));

  const std::string token = start_session(client);
  ASSERT_EQ(token.size(), 32u);
  const std::string video_bytes = read_file(pool_ / "bbie9s.real.mp4");
  std::set<std::string> videos_seen;
  for (std::size_t pair = 1; pair <= 12; ++pair) {
    const std::string url = "/p/" + token + "/" + std::to_string(pair);
    const httplib::Result page = client.Get(url);
    ASSERT_TRUE(page);
    ASSERT_EQ(page->status, 200) << url;
    EXPECT_EQ(page->get_header_value("Content-Type"), "text/html; charset=utf-8");
    EXPECT_THAT(page->body, HasSubstr("Pair " + std::to_string(pair) + " of 12"));
    // Double blind: no method, clip or file name anywhere in the page; videos by opaque id only.
    for (const std::string_view name : {"dpds", "slds", "brand", "bbie9s", "bgwu8p", ".mp4"})
      EXPECT_THAT(page->body, Not(HasSubstr(name))) << url;
    const std::regex source("<video id=\"(left|right)\"[^>]*><source src=\"(/v/[0-9a-f]{16})\" type=\"video/mp4\">");
    std::vector<std::string> sources;
    for (auto it = std::sregex_iterator(page->body.begin(), page->body.end(), source); it != std::sregex_iterator();
         ++it)
      sources.push_back((*it)[2].str());
    ASSERT_EQ(sources.size(), 2u) << page->body;
    EXPECT_NE(sources[0], sources[1]);
    videos_seen.insert(sources.begin(), sources.end());
    if (pair == 1) {
      const httplib::Result video = client.Get(sources[0]);
      ASSERT_TRUE(video);
      EXPECT_EQ(video->status, 200);
      EXPECT_EQ(video->get_header_value("Content-Type"), "video/mp4");
      EXPECT_EQ(video->body, video_bytes);
      // Seeking: a byte range.
      const httplib::Result part = client.Get(sources[1], {{"Range", "bytes=100-199"}});
      ASSERT_TRUE(part);
      EXPECT_EQ(part->status, 206);
      EXPECT_EQ(part->body, video_bytes.substr(100, 100));
      EXPECT_EQ(part->get_header_value("Content-Range"), "bytes 100-199/" + std::to_string(video_bytes.size()));
      const httplib::Result beyond = client.Get(sources[1], {{"Range", "bytes=99999999-"}});
      ASSERT_TRUE(beyond);
      EXPECT_EQ(beyond->status, 416);
      EXPECT_EQ(beyond->get_header_value("Content-Range"), "bytes */" + std::to_string(video_bytes.size()));
      const httplib::Result clamped = client.Get(sources[1], {{"Range", "bytes=100-99999999"}});
      ASSERT_TRUE(clamped);
      EXPECT_EQ(clamped->status, 206);
      EXPECT_EQ(clamped->body, video_bytes.substr(100));
      const httplib::Result tail = client.Get(sources[1], {{"Range", "bytes=-50"}});
      ASSERT_TRUE(tail);
      EXPECT_EQ(tail->status, 206);
      EXPECT_EQ(tail->body, video_bytes.substr(video_bytes.size() - 50));
    }
    const httplib::Result answered = client.Post(url, "choice=" + choice_for(pair), kForm);
    ASSERT_TRUE(answered);
    ASSERT_EQ(answered->status, 303);
    EXPECT_EQ(answered->get_header_value("Location"),
              pair < 12 ? "/p/" + token + "/" + std::to_string(pair + 1) : "/p/" + token + "/done");
  }
  EXPECT_EQ(videos_seen.size(), 8u);  // two clips x four methods, each its own id
  const httplib::Result done = client.Get("/p/" + token + "/done");
  ASSERT_TRUE(done);
  EXPECT_EQ(done->status, 200);
  EXPECT_THAT(done->body, HasSubstr("All 12 answers are recorded"));
  const httplib::Result again = client.Post("/p/" + token + "/12", "choice=left", kForm);
  ASSERT_TRUE(again);
  EXPECT_EQ(again->status, 409);
  const httplib::Result back = client.Get("/p/" + token + "/5");
  ASSERT_TRUE(back);
  EXPECT_EQ(back->status, 303);
  EXPECT_EQ(back->get_header_value("Location"), "/p/" + token + "/done");

  // A second participant answers three pairs and leaves.
  const std::string second = start_session(client);
  ASSERT_EQ(second.size(), 32u);
  EXPECT_NE(second, token);
  for (std::size_t pair = 1; pair <= 3; ++pair) {
    ASSERT_TRUE(client.Get("/p/" + second + "/" + std::to_string(pair)));
    const httplib::Result answered = client.Post("/p/" + second + "/" + std::to_string(pair), "choice=right", kForm);
    ASSERT_TRUE(answered);
    EXPECT_EQ(answered->status, 303);
  }

  server->signal(SIGTERM);
  EXPECT_EQ(server->wait(15s), std::optional<int>(0));
  EXPECT_THAT(server->read_all(1s), HasSubstr("stopped"));

  // Restarted on the same database, the unfinished session resumes at its fourth pair.
  const int restarted = start_server(server, db);
  ASSERT_GT(restarted, 0) << read_file(temp("serve.err"));
  httplib::Client after("127.0.0.1", restarted);
  const httplib::Result resume = after.Get("/", {{"Cookie", "other=1; lipmotion_survey=" + second}});
  ASSERT_TRUE(resume);
  EXPECT_THAT(resume->body, HasSubstr("href=\"/p/" + second + "/4\""));
  ASSERT_TRUE(after.Get("/p/" + second + "/4"));
  const httplib::Result fourth = after.Post("/p/" + second + "/4", "choice=undecided", kForm);
  ASSERT_TRUE(fourth);
  EXPECT_EQ(fourth->status, 303);
  server->signal(SIGINT);
  EXPECT_EQ(server->wait(15s), std::optional<int>(0));

  const CliResult analysed = run_cli({"survey", "analyse", db.string(), "-o", temp("report").string()});
  ASSERT_EQ(analysed.exit_code, 0) << analysed.err;
  EXPECT_THAT(analysed.out, HasSubstr("16 answers of 2 participants"));
  const std::vector<std::string> responses = lines_of(temp("report/responses.csv"));
  ASSERT_EQ(responses.size(), 17u);
  EXPECT_EQ(responses[0], "participant,pair,clip,left_method,right_method,choice,chosen_method,response_s,answered_at");
  std::map<std::string, int> shown;
  for (std::size_t k = 1; k < responses.size(); ++k) {
    const std::vector<std::string_view> f = split(responses[k], ',');
    ASSERT_EQ(f.size(), 9u) << responses[k];
    const std::size_t pair = std::stoul(std::string(f[1]));
    const std::string expected = f[0] == "0" ? choice_for(pair) : pair == 4 ? "undecided" : "right";
    EXPECT_EQ(f[5], expected) << responses[k];
    EXPECT_EQ(f[6], expected == "left" ? f[3] : expected == "right" ? f[4] : std::string_view()) << responses[k];
    EXPECT_TRUE(f[2] == "bbie9s" || f[2] == "bgwu8p") << responses[k];
    EXPECT_FALSE(f[7].empty()) << "every pair page was shown before its answer";
    ++shown[std::string(f[3])];
    ++shown[std::string(f[4])];
  }
  // The complete session shows each method in 6 pairs; the methods of the partial one add up.
  int appearances = 0;
  for (const auto& [method, count] : shown) appearances += count;
  EXPECT_EQ(appearances, 32);
  const std::vector<std::string> table = lines_of(temp("report/table.csv"));
  ASSERT_EQ(table.size(), 7u);
  EXPECT_EQ(table[0], "method_a,prefer_a,undecided,prefer_b,method_b,p_value,p_holm");
  int counted = 0;
  for (std::size_t k = 1; k < table.size(); ++k) {
    const std::vector<std::string_view> f = split(table[k], ',');
    counted += std::stoi(std::string(f[1])) + std::stoi(std::string(f[2])) + std::stoi(std::string(f[3]));
  }
  EXPECT_EQ(counted, 16);
  const nlohmann::json report = nlohmann::json::parse(read_file(temp("report/report.json")));
  // Participant 0: pairs 1 5 7 11 left (odd, not multiples of 3), 2 4 8 10 right, 3 6 9 12
  // undecided; participant 1: 3 right and 1 undecided.
  EXPECT_EQ(report["sides"]["left"], 4);
  EXPECT_EQ(report["sides"]["right"], 7);
  EXPECT_EQ(report["sides"]["undecided"], 5);
  EXPECT_EQ(report["participants"][0]["answered"], 12);
  EXPECT_EQ(report["participants"][1]["answered"], 4);
  EXPECT_TRUE(fs::exists(temp("report/report.md")));

  const CliResult complete = run_cli(
      {"-q", "survey", "analyse", db.string(), "-o", temp("complete").string(), "--complete-only", "--no-figures"});
  ASSERT_EQ(complete.exit_code, 0) << complete.err;
  EXPECT_EQ(complete.out + complete.err, "") << "-q prints nothing";
  const nlohmann::json only = nlohmann::json::parse(read_file(temp("complete/report.json")));
  EXPECT_EQ(only["responses"], 12);
  EXPECT_EQ(only["excluded_responses"], 4);
  for (const nlohmann::json& share : only["shares"]) EXPECT_EQ(share["shown"], 6);

  // Without gnuplot the numbers are still written, and the one error line says what is missing.
  const std::string path = std::getenv("PATH") ? std::getenv("PATH") : "";
  setenv("PATH", temp("no-programs-here").c_str(), 1);
  const CliResult bare = run_cli({"survey", "analyse", db.string(), "-o", temp("bare").string()});
  setenv("PATH", path.c_str(), 1);
  EXPECT_TRUE(
      is_one_error_line(bare, "the numeric report was written, but not the figure: gnuplot is not installed", 1));
  EXPECT_THAT(read_file(temp("bare/report.md")), HasSubstr("(No figure: gnuplot is not installed"));
  EXPECT_TRUE(fs::exists(temp("bare/table.csv")));
  EXPECT_FALSE(fs::exists(temp("bare/figure_judged_real.png")));
}

TEST_F(SurveySession, BadRequestsGetAnErrorAndTheServerStaysUp) {
  std::unique_ptr<ChildProcess> server;
  const int port = start_server(server, temp("responses.sqlite"));
  ASSERT_GT(port, 0) << read_file(temp("serve.err"));
  httplib::Client client("127.0.0.1", port);
  client.set_read_timeout(10, 0);
  const std::string token = start_session(client);
  ASSERT_EQ(token.size(), 32u);
  const std::string first = "/p/" + token + "/1";
  const auto status_of = [](const httplib::Result& result) { return result ? result->status : -1; };

  EXPECT_EQ(status_of(client.Post("/p/" + token + "/2", "choice=left", kForm)), 409);  // not reached yet
  EXPECT_EQ(status_of(client.Post("/p/" + token + "/0", "choice=left", kForm)), 409);
  EXPECT_EQ(status_of(client.Post(first, "choice=maybe", kForm)), 400);
  EXPECT_EQ(status_of(client.Post(first, "choice=left&choice=right", kForm)), 400);
  EXPECT_EQ(status_of(client.Post(first, std::string("\x00\xff\xfe garbage", 11), "application/octet-stream")), 400);
  EXPECT_EQ(status_of(client.Post(first, "{\"choice\": \"left\"}", "application/json")), 400);
  EXPECT_EQ(status_of(client.Post(first, "choice=" + std::string(10000, 'l'), kForm)), 413);
  EXPECT_EQ(status_of(client.Post("/p/" + std::string(32, 'a') + "/1", "choice=left", kForm)), 404);
  EXPECT_EQ(status_of(client.Get("/p/" + std::string(32, 'a') + "/1")), 404);
  EXPECT_EQ(status_of(client.Get("/p/not-a-token/1")), 404);
  EXPECT_EQ(status_of(client.Get("/p/" + token + "/99999999999")), 404);
  EXPECT_EQ(status_of(client.Get("/v/0123456789abcdef")), 404);
  EXPECT_EQ(status_of(client.Get("/v/../../etc/passwd")), 404);
  EXPECT_EQ(status_of(client.Get("/survey.json")), 404);
  EXPECT_EQ(status_of(client.Delete("/")), 404);
  // Not HTTP: the connection is closed unanswered (tests/survey/limits_test.cpp has the rest).
  EXPECT_EQ(raw_exchange(port, "GARBAGE\r\n\r\n"), "");
  EXPECT_EQ(raw_exchange(port, std::string(2000, '\xff') + "\r\n\r\n"), "");
  EXPECT_THAT(raw_exchange(port, "GET / HTTP/1.1\r\nHost: x\r\nContent-Length: -5\r\n\r\n"), HasSubstr("HTTP/1.1"));

  // Still up, and the session is untouched: pair 1 is still the one to answer.
  const httplib::Result page = client.Get(first);
  ASSERT_TRUE(page);
  EXPECT_EQ(page->status, 200);
  const httplib::Result answered = client.Post(first, "choice=undecided", kForm);
  ASSERT_TRUE(answered);
  EXPECT_EQ(answered->status, 303);
  EXPECT_FALSE(server->wait(0ms).has_value()) << "the server died";
}

TEST_F(SurveySession, ConcurrentParticipantsAndRacingDuplicatesAreRecordedExactlyOnce) {
  const fs::path db = temp("responses.sqlite");
  std::unique_ptr<ChildProcess> server;
  const int port = start_server(server, db);
  ASSERT_GT(port, 0) << read_file(temp("serve.err"));
  // Six participants at once, each sending every answer twice from two connections at the same
  // time: one of each pair of posts is recorded (303), the other refused (409).
  constexpr int kParticipants = 6;
  std::vector<std::thread> threads;
  std::vector<int> recorded(kParticipants, 0), refused(kParticipants, 0), other(kParticipants, 0);
  for (int p = 0; p < kParticipants; ++p)
    threads.emplace_back([&, p] {
      httplib::Client client("127.0.0.1", port), twin("127.0.0.1", port);
      client.set_read_timeout(20, 0);
      twin.set_read_timeout(20, 0);
      const std::string token = start_session(client);
      if (token.empty()) return;
      for (std::size_t pair = 1; pair <= 12; ++pair) {
        const std::string url = "/p/" + token + "/" + std::to_string(pair);
        client.Get(url);
        int statuses[2] = {-1, -1};
        std::thread second([&] {
          const httplib::Result r = twin.Post(url, "choice=left", kForm);
          statuses[1] = r ? r->status : -1;
        });
        const httplib::Result r = client.Post(url, "choice=right", kForm);
        statuses[0] = r ? r->status : -1;
        second.join();
        for (const int status : statuses) ++(status == 303 ? recorded[p] : status == 409 ? refused[p] : other[p]);
      }
    });
  for (std::thread& thread : threads) thread.join();
  for (int p = 0; p < kParticipants; ++p) {
    EXPECT_EQ(recorded[p], 12) << p;
    EXPECT_EQ(refused[p], 12) << p;
    EXPECT_EQ(other[p], 0) << p;
  }
  server->signal(SIGTERM);
  ASSERT_EQ(server->wait(15s), std::optional<int>(0));

  const CliResult analysed =
      run_cli({"-q", "survey", "analyse", db.string(), "-o", temp("report").string(), "--no-figures"});
  ASSERT_EQ(analysed.exit_code, 0) << analysed.err;
  const nlohmann::json report = nlohmann::json::parse(read_file(temp("report/report.json")));
  EXPECT_EQ(report["responses"], 12 * kParticipants);
  ASSERT_EQ(report["participants"].size(), static_cast<std::size_t>(kParticipants));
  for (const nlohmann::json& person : report["participants"]) EXPECT_EQ(person["answered"], 12);
  for (const nlohmann::json& pair : report["pairs"])
    EXPECT_EQ(pair["prefer_a"].get<int>() + pair["undecided"].get<int>() + pair["prefer_b"].get<int>(),
              2 * kParticipants);
}

TEST_F(SurveySession, AHeadlessBrowserLoadsAPairPageWithBothVideos) {
  const char* path = std::getenv("PATH");
  fs::path chromium;
  for (const std::string_view dir : split(path ? path : "", ':'))
    if (fs::exists(fs::path(dir) / "chromium")) chromium = fs::path(dir) / "chromium";
  if (chromium.empty()) GTEST_SKIP() << "chromium is not installed (scripts/setup installs it)";

  std::unique_ptr<ChildProcess> server;
  const int port = start_server(server, temp("responses.sqlite"));
  ASSERT_GT(port, 0) << read_file(temp("serve.err"));
  httplib::Client client("127.0.0.1", port);
  const std::string token = start_session(client);
  ASSERT_EQ(token.size(), 32u);
  const std::string url = "http://127.0.0.1:" + std::to_string(port) + "/p/" + token + "/1";
  ChildProcess browser(
      {chromium.string(), "--headless", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--no-first-run",
       "--mute-audio", "--user-data-dir=" + temp("profile").string(), "--virtual-time-budget=3000", "--dump-dom", url},
      temp("chromium.err").string());
  ASSERT_TRUE(browser.started());
  const std::string dom = browser.read_all(60s);
  const std::optional<int> status = browser.wait(10s);
  ASSERT_TRUE(status.has_value()) << "chromium did not finish within a minute";
  ASSERT_EQ(*status, 0) << read_file(temp("chromium.err"));
  EXPECT_THAT(dom, HasSubstr("Pair 1 of 12"));
  EXPECT_THAT(dom, HasSubstr("<video id=\"left\""));
  EXPECT_THAT(dom, HasSubstr("<video id=\"right\""));
  EXPECT_THAT(dom, HasSubstr("value=\"undecided\""));
}

}  // namespace
}  // namespace lipmotion::testing
