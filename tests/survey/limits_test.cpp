// The survey server under abuse, over raw sockets against `lipmotion survey serve`: slow senders,
// idle and keep-alive connections that must not delay a new participant, deadlines, the
// connection limit's refusal, bodies and headers refused at once in bounded memory, ambiguous
// requests refused, replies in one piece, and 10,000 mutated requests that must not bring it down.
// The test file is hand-made over stand-in videos (the server checks that they exist, and sends
// their bytes), so every server starts at once.
#include <signal.h>

#include <atomic>
#include <deque>
#include <fstream>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/text.hpp"
#include "support/child_process.hpp"
#include "support/loopback_socket.hpp"
#include "support/test_support.hpp"

namespace lipmotion::testing {
namespace {
namespace fs = std::filesystem;
using namespace std::chrono_literals;
using ::testing::HasSubstr;
using ::testing::StartsWith;
using Clock = std::chrono::steady_clock;

const std::string kToken(32, 'a');  // no such participant: answers to it are read, then refused

double seconds_since(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

std::string status_line(const std::string& reply) { return reply.substr(0, reply.find("\r\n")); }

// The status line of `GET /` on a new connection, and how long the whole page took.
std::pair<std::string, double> timed_start_page(int port) {
  const Clock::time_point start = Clock::now();
  LoopbackSocket client(port);
  client.send("GET / HTTP/1.1\r\nHost: survey\r\nConnection: close\r\n\r\n");
  const std::string reply = client.read_until_closed();
  return {status_line(reply), seconds_since(start)};
}

// The server's resident memory now and at its peak (KiB), from /proc.
std::pair<long, long> memory_kib(int pid) {
  std::ifstream status("/proc/" + std::to_string(pid) + "/status");
  long now = -1, peak = -1;
  for (std::string line; std::getline(status, line);) {
    if (line.starts_with("VmRSS:")) now = std::stol(line.substr(6));
    if (line.starts_with("VmHWM:")) peak = std::stol(line.substr(6));
  }
  return {now, peak};
}

class SurveyLimits : public TempDirTest {
 protected:
  void SetUp() override {
    TempDirTest::SetUp();
    fs::create_directories(temp("pool"));
    write_file(temp("pool/c1.real.mp4"), std::string(100000, 'r'));
    write_file(temp("pool/c1.dpds.mp4"), std::string(100000, 'd'));
    write_file(temp("survey.json"),
               R"({"format": "lipmotion-survey", "version": 1, "test_id": "00112233aabbccdd", "seed": 1,
      "methods": ["real", "dpds"], "clips": ["c1"],
      "videos": [{"id": "0011223344556677", "clip": "c1", "method": "real", "file": "pool/c1.real.mp4", "bytes": 100000, "seconds": 3},
                 {"id": "8899aabbccddeeff", "clip": "c1", "method": "dpds", "file": "pool/c1.dpds.mp4", "bytes": 100000, "seconds": 3}]})");
  }

  // Starts the server with extra options; returns its port (0 when it did not start).
  int start_server(const std::vector<std::string>& options = {}) {
    std::vector<std::string> argv = {
        LIPMOTION_BINARY, "survey", "serve", temp("survey.json").string(), "--db", temp("responses.sqlite").string(),
        "--port",         "0"};
    argv.insert(argv.end(), options.begin(), options.end());
    server_ = std::make_unique<ChildProcess>(argv, temp("serve.err").string());
    return server_->read_server_port(20s);
  }
  void expect_still_serving(int port) {
    EXPECT_FALSE(server_->wait(0ms).has_value()) << "the server died: " << read_file(temp("serve.err"));
    EXPECT_THAT(timed_start_page(port).first, HasSubstr(" 200 "));
  }

  std::unique_ptr<ChildProcess> server_;
};

TEST_F(SurveyLimits, SlowSendersIdleAndKeptAliveConnectionsDoNotDelayANewParticipant) {
  const int port = start_server();
  ASSERT_GT(port, 0) << read_file(temp("serve.err"));
  // 8 connections sending their headers a byte at a time, 200 connections that send nothing,
  // 48 browsers keeping their connection open after a page: all at once.
  std::vector<LoopbackSocket> slow, idle, kept;
  for (int k = 0; k < 8; ++k) {
    slow.emplace_back(port);
    slow.back().send("GET / HTTP/1.1\r\nHost: survey\r\nX-Slow: ");
  }
  for (int k = 0; k < 200; ++k) idle.emplace_back(port);
  for (int k = 0; k < 48; ++k) {
    kept.emplace_back(port);
    kept.back().send("GET / HTTP/1.1\r\nHost: survey\r\n\r\n");
    ASSERT_THAT(status_line(kept.back().read_response()), HasSubstr(" 200 ")) << k;
  }
  std::atomic<bool> sending = true;
  std::thread trickle([&] {
    while (sending) {
      for (LoopbackSocket& socket : slow) socket.send("x");
      std::this_thread::sleep_for(100ms);
    }
  });
  for (int k = 0; k < 5; ++k) {
    const auto [status, seconds] = timed_start_page(port);
    EXPECT_THAT(status, HasSubstr(" 200 "));
    EXPECT_LT(seconds, 1.0) << "a new participant waited";
  }
  sending = false;
  trickle.join();
  for (LoopbackSocket& socket : kept) {  // the kept-alive connections still serve
    socket.send("GET / HTTP/1.1\r\nHost: survey\r\n\r\n");
    EXPECT_THAT(status_line(socket.read_response()), HasSubstr(" 200 "));
  }
}

TEST_F(SurveyLimits, ARequestMustArriveWholeWithinTheTimeout) {
  const int port = start_server({"--timeout", "1"});
  ASSERT_GT(port, 0) << read_file(temp("serve.err"));
  LoopbackSocket slow(port), idle(port), kept(port);
  kept.send("GET / HTTP/1.1\r\nHost: survey\r\n\r\n");
  ASSERT_THAT(status_line(kept.read_response()), HasSubstr(" 200 "));
  slow.send("GET / HTTP/1.1\r\nHost: survey\r\n");
  const Clock::time_point start = Clock::now();
  bool cut = false;
  while (!cut && seconds_since(start) < 5) {  // a byte every 100 ms: never silent, never done
    slow.send("X");
    cut = slow.closed_within(100ms);
  }
  EXPECT_TRUE(cut) << "a request sent a byte at a time was not cut off";
  EXPECT_GT(seconds_since(start), 0.8);
  EXPECT_TRUE(idle.closed_within(4s)) << "a connection that sent nothing stayed open";
  EXPECT_TRUE(kept.closed_within(4s)) << "an idle kept-alive connection stayed open";
  expect_still_serving(port);
}

TEST_F(SurveyLimits, ConnectionsBeyondTheLimitAreToldTheServerIsBusy) {
  const int port = start_server({"--max-connections", "4"});
  ASSERT_GT(port, 0) << read_file(temp("serve.err"));
  {
    std::vector<LoopbackSocket> held;
    for (int k = 0; k < 4; ++k) held.emplace_back(port);
    std::this_thread::sleep_for(300ms);  // accepted by the server
    LoopbackSocket late(port);
    late.send("GET / HTTP/1.1\r\nHost: survey\r\n\r\n");
    const std::string reply = late.read_until_closed();
    EXPECT_THAT(status_line(reply), HasSubstr(" 503 "));
    EXPECT_THAT(reply, HasSubstr("too many visitors"));
  }
  std::this_thread::sleep_for(300ms);
  expect_still_serving(port);
}

TEST_F(SurveyLimits, HugeBodiesAndHeadersAreRefusedAtOnceInBoundedMemory) {
  const int port = start_server();
  ASSERT_GT(port, 0) << read_file(temp("serve.err"));
  std::this_thread::sleep_for(200ms);
  const long resident_before = memory_kib(server_->pid()).first;
  const std::string answer = "POST /p/" + kToken +
                             "/1 HTTP/1.1\r\nHost: survey\r\n"
                             "Content-Type: application/x-www-form-urlencoded\r\n";
  // Sends `head` and then `filler` until the server answers and closes (or `limit` bytes); the
  // status line, and how many bytes it took.
  const auto flood = [&](const std::string& head, const std::string& filler, std::size_t limit) {
    LoopbackSocket client(port);
    client.send(head);
    std::size_t sent = 0;
    while (sent < limit && client.send(filler)) sent += filler.size();
    return std::pair{status_line(client.read_until_closed()), sent};
  };
  const std::string chunk = "10000\r\n" + std::string(0x10000, 'c') + "\r\n";
  const auto [chunked, chunked_sent] =
      flood(answer + "Transfer-Encoding: chunked\r\n\r\n", chunk, std::size_t{1} << 30);
  EXPECT_THAT(chunked, HasSubstr(" 411 "));
  EXPECT_LT(chunked_sent, std::size_t{64} << 20) << "a 1 GiB chunked body was read on";
  const auto [sized, sized_sent] =
      flood(answer + "Content-Length: 1073741824\r\n\r\n", std::string(0x10000, 's'), std::size_t{1} << 30);
  EXPECT_THAT(sized, HasSubstr(" 413 "));
  EXPECT_LT(sized_sent, std::size_t{64} << 20);
  const auto [unsized, unsized_sent] = flood(answer + "\r\n", std::string(0x10000, 'u'), std::size_t{256} << 20);
  EXPECT_THAT(unsized, HasSubstr(" 400 ")) << "no length: no body, and what follows is not a request";
  EXPECT_LT(unsized_sent, std::size_t{64} << 20);
  std::string headers;
  for (int k = 0; k < 1000; ++k) headers += "X-Header-" + std::to_string(k) + ": value\r\n";
  const auto [many, many_sent] = flood("GET / HTTP/1.1\r\nHost: survey\r\n", headers, std::size_t{30} << 20);
  EXPECT_THAT(many, HasSubstr(" 431 "));
  EXPECT_LT(many_sent, std::size_t{64} << 20);

  const auto [resident_after, peak] = memory_kib(server_->pid());
  EXPECT_LT(peak, 64 * 1024) << "peak resident memory, KiB";
  EXPECT_LT(resident_after, resident_before * 11 / 10 + 1024)
      << "resident memory after, KiB (before: " << resident_before << ")";
  expect_still_serving(port);
}

TEST_F(SurveyLimits, AmbiguousAndMalformedRequestsAreRefused) {
  const int port = start_server();
  ASSERT_GT(port, 0) << read_file(temp("serve.err"));
  const std::string post = "POST /p/" + kToken + "/1 HTTP/1.1\r\n";
  const std::vector<std::pair<std::string, std::string>> requests = {
      {"no Host", "GET / HTTP/1.1\r\n\r\n"},
      {"no Host, HTTP/1.0", "GET / HTTP/1.0\r\n\r\n"},
      {"two Hosts", "GET / HTTP/1.1\r\nHost: a\r\nHost: b\r\n\r\n"},
      {"two Content-Lengths", post + "Host: s\r\nContent-Length: 5\r\nContent-Length: 12\r\n\r\nchoice=left"},
      {"Content-Length and chunked",
       post + "Host: s\r\nContent-Length: 5\r\nTransfer-Encoding: chunked\r\n\r\n0\r\n\r\n"},
      {"a negative length", "GET / HTTP/1.1\r\nHost: s\r\nContent-Length: -5\r\n\r\n"},
      {"a header without a colon", "GET / HTTP/1.1\r\nHost: s\r\nNo colon here\r\n\r\n"},
      {"a space before the colon", "GET / HTTP/1.1\r\nHost: s\r\nX-Name : v\r\n\r\n"},
      {"a name that is not a token", "GET / HTTP/1.1\r\nHost: s\r\nX(a): v\r\n\r\n"},
  };
  for (const auto& [what, bytes] : requests) {
    LoopbackSocket client(port);
    client.send(bytes);
    const std::string reply = client.read_until_closed();
    EXPECT_THAT(status_line(reply), StartsWith("HTTP/1.1 400")) << what;
  }
  // Not HTTP at all: nothing to answer in, the connection is closed.
  for (const std::string& bytes : {std::string("GARBAGE\r\n\r\n"), std::string(2000, '\xff') + "\r\n\r\n"}) {
    LoopbackSocket client(port);
    client.send(bytes);
    EXPECT_EQ(client.read_until_closed(), "");
  }
  expect_still_serving(port);
}

TEST_F(SurveyLimits, RepliesOnOneConnectionDoNotStall) {
  const int port = start_server();
  ASSERT_GT(port, 0) << read_file(temp("serve.err"));
  LoopbackSocket client(port);
  const Clock::time_point start = Clock::now();
  constexpr int kRequests = 50;
  for (int k = 0; k < kRequests; ++k) {
    client.send(k % 2 ? "GET / HTTP/1.1\r\nHost: survey\r\n\r\n"
                      : "GET /v/0011223344556677 HTTP/1.1\r\nHost: survey\r\nRange: bytes=100-199\r\n\r\n");
    const std::string reply = client.read_response();
    ASSERT_THAT(status_line(reply), HasSubstr(k % 2 ? " 200 " : " 206 ")) << k;
    if (k % 2 == 0) {
      EXPECT_EQ(reply.substr(reply.size() - 100), std::string(100, 'r'));
    }
  }
  // A stall per reply (headers and body sent apart under Nagle) would add up to seconds.
  EXPECT_LT(seconds_since(start), 1.0) << kRequests << " requests on one connection";
}

// Seed requests (what the survey receives) cut, spliced, flipped and repeated at random.
std::string mutated(const std::vector<std::string>& seeds, std::mt19937& random) {
  std::string bytes = seeds[random() % seeds.size()];
  const int edits = 1 + static_cast<int>(random() % 4);
  for (int k = 0; k < edits && !bytes.empty(); ++k) {
    const std::size_t at = random() % bytes.size();
    switch (random() % 6) {
      case 0:
        bytes[at] = static_cast<char>(random());
        break;
      case 1:
        bytes.insert(at, 1, static_cast<char>(random()));
        break;
      case 2:
        bytes.erase(at, random() % 16);
        break;
      case 3:
        bytes.insert(at, bytes.substr(random() % bytes.size(), random() % 64));
        break;
      case 4:
        bytes.insert(at, random() % 2 ? "\r\n" : ":");
        break;
      case 5:
        bytes.insert(at, std::string(random() % 5000, static_cast<char>("a9- \r\n,%"[random() % 8])));
        break;
    }
  }
  return bytes;
}

TEST_F(SurveyLimits, TenThousandMutatedRequestsDoNotBringItDown) {
  // With a 1 s deadline, a mutation that leaves a request unfinished is cut within about a second.
  const int port = start_server({"--timeout", "1"});
  ASSERT_GT(port, 0) << read_file(temp("serve.err"));
  const std::string form = "Content-Type: application/x-www-form-urlencoded\r\n";
  const std::vector<std::string> seeds = {
      "GET / HTTP/1.1\r\nHost: survey\r\nCookie: lipmotion_survey=" + kToken + "\r\n\r\n",
      "POST /start HTTP/1.1\r\nHost: survey\r\nContent-Length: 0\r\n\r\n",
      "POST /p/" + kToken + "/1 HTTP/1.1\r\nHost: survey\r\n" + form + "Content-Length: 11\r\n\r\nchoice=left",
      "POST /p/" + kToken + "/1 HTTP/1.1\r\nHost: survey\r\n" + form +
          "Transfer-Encoding: chunked\r\n\r\nb\r\nchoice=left\r\n0\r\n\r\n",
      "GET /v/0011223344556677 HTTP/1.1\r\nHost: survey\r\nRange: bytes=0-99, -5\r\n\r\n",
      "GET /p/" + kToken + "/done HTTP/1.1\r\nHost: survey\r\n\r\nGET / HTTP/1.1\r\nHost: survey\r\n\r\n",
  };
  constexpr int kThreads = 4, kPerThread = 2500, kInFlight = 100;
  std::atomic<int> unanswered = 0;
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t)
    threads.emplace_back([&, t] {
      std::mt19937 random(1234u + static_cast<unsigned>(t));
      std::deque<std::pair<LoopbackSocket, Clock::time_point>> open;
      // Answered or closed within the deadline: either way the server must finish with it.
      const auto finish_oldest = [&] {
        const auto left =
            std::chrono::duration_cast<std::chrono::milliseconds>(open.front().second + 3s - Clock::now());
        if (!open.front().first.closed_within(std::max(left, std::chrono::milliseconds(1)))) ++unanswered;
        open.pop_front();
      };
      for (int k = 0; k < kPerThread; ++k) {
        LoopbackSocket client(port, 3s);
        client.send(mutated(seeds, random));
        client.end_sending();
        open.emplace_back(std::move(client), Clock::now());
        if (open.size() >= kInFlight) finish_oldest();
      }
      while (!open.empty()) finish_oldest();
    });
  for (std::thread& thread : threads) thread.join();
  EXPECT_EQ(unanswered, 0);
  expect_still_serving(port);
  server_->signal(SIGTERM);
  EXPECT_EQ(server_->wait(15s), std::optional<int>(0));
}

}  // namespace
}  // namespace lipmotion::testing
