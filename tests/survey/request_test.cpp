// The server's reading of a request apart from its framing (survey/request.hpp).
#include "survey/request.hpp"
#include "web/request_checks.hpp"

#include <gtest/gtest.h>

namespace lipmotion::survey {
namespace {

using Headers = std::vector<std::pair<std::string, std::string>>;
constexpr const char* kToken = "0123456789abcdef0123456789abcdef";

TEST(RequestRoute, EachRouteAndItsParts) {
  using Kind = Route::Kind;
  EXPECT_EQ(route_of("GET", "/").kind, Kind::start_page);
  EXPECT_EQ(route_of("HEAD", "/").kind, Kind::start_page);
  EXPECT_EQ(route_of("POST", "/start").kind, Kind::start);
  const Route pair = route_of("GET", std::string("/p/") + kToken + "/12");
  EXPECT_EQ(pair.kind, Kind::pair_page);
  EXPECT_EQ(pair.token, kToken);
  EXPECT_EQ(pair.pair, "12");
  EXPECT_EQ(route_of("POST", std::string("/p/") + kToken + "/3").kind, Kind::answer);
  EXPECT_EQ(route_of("GET", std::string("/p/") + kToken + "/done").kind, Kind::done);
  const Route video = route_of("GET", "/v/0011223344556677");
  EXPECT_EQ(video.kind, Kind::video);
  EXPECT_EQ(video.video, "0011223344556677");
}

TEST(RequestRoute, AnythingElseIsNotFound) {
  using Kind = Route::Kind;
  for (const std::string& path :
       {std::string("/start/"), std::string("/p/") + kToken + "/1234567", std::string("/p/") + kToken + "/",
        std::string("/p/") + kToken + "/-1", std::string("/p/0123456789ABCDEF0123456789ABCDEF/1"),
        std::string("/p/") + kToken + "x/1", std::string("/p/") + kToken, std::string("/v/0011223344556677/"),
        std::string("/v/../../etc/passwd"), std::string("/v/001122334455667"), std::string("//"), std::string()})
    EXPECT_EQ(route_of("GET", path).kind, Kind::not_found) << path;
  EXPECT_EQ(route_of("POST", "/").kind, Kind::not_found);
  EXPECT_EQ(route_of("GET", "/start").kind, Kind::not_found);
  EXPECT_EQ(route_of("POST", std::string("/p/") + kToken + "/done").kind, Kind::not_found);
  EXPECT_EQ(route_of("DELETE", std::string("/p/") + kToken + "/1").kind, Kind::not_found);
}

int refusal_of(const Headers& headers) {
  const std::optional<web::Refusal> refused = web::refuse_headers(headers, kMaxRequestBody);
  return refused ? refused->status : 0;
}

TEST(RequestHeaders, SmugglingFormsAndOversizedBodiesAreRefused) {
  EXPECT_EQ(refusal_of({{"Host", "survey"}}), 0);
  EXPECT_EQ(refusal_of({{"host", "survey"}, {"Content-Length", "11"}}), 0);
  EXPECT_EQ(refusal_of({}), 400);
  EXPECT_EQ(refusal_of({{"Host", "a"}, {"HOST", "b"}}), 400);
  EXPECT_EQ(refusal_of({{"Host", "a"}, {"Bad Name", "x"}}), 400);
  EXPECT_EQ(refusal_of({{"Host", "a"}, {"Content-Length", "1"}, {"content-length", "1"}}), 400);
  EXPECT_EQ(refusal_of({{"Host", "a"}, {"Content-Length", "1"}, {"Transfer-Encoding", "chunked"}}), 400);
  EXPECT_EQ(refusal_of({{"Host", "a"}, {"Content-Length", "-1"}}), 400);
  EXPECT_EQ(refusal_of({{"Host", "a"}, {"Content-Length", "1e3"}}), 400);
  EXPECT_EQ(refusal_of({{"Host", "a"}, {"Transfer-Encoding", "chunked"}}), 411);
  EXPECT_EQ(refusal_of({{"Host", "a"}, {"Content-Length", "4097"}}), 413);
  EXPECT_EQ(refusal_of({{"Host", "a"}, {"Content-Length", "99999999999999999999999"}}), 400);
}

TEST(RequestAnswer, OneChoiceInAFormBody) {
  const std::string form = "application/x-www-form-urlencoded";
  EXPECT_EQ(answer_choice(form, "choice=left"), Choice::left);
  EXPECT_EQ(answer_choice(form + "; charset=UTF-8", "x=1&choice=undecided"), Choice::undecided);
  EXPECT_EQ(answer_choice("Application/X-WWW-Form-Urlencoded", "ch%6Fice=r%69ght"), Choice::right);
  EXPECT_EQ(answer_choice(form, "choice=left&choice=right"), std::nullopt);
  EXPECT_EQ(answer_choice(form, "choice=left'--"), std::nullopt);
  EXPECT_EQ(answer_choice(form, "choice"), std::nullopt);
  EXPECT_EQ(answer_choice(form, "choice=%"), std::nullopt);
  EXPECT_EQ(answer_choice("text/plain", "choice=left"), std::nullopt);
}

TEST(RequestCookie, TheSurveysCookieAmongOthers) {
  EXPECT_EQ(session_cookie(std::string("a=1; lipmotion_survey=") + kToken + "; b=2"), kToken);
  EXPECT_EQ(session_cookie("lipmotion_survey="), "");
  EXPECT_EQ(session_cookie("other_lipmotion_survey=x"), std::nullopt);
  EXPECT_EQ(session_cookie(""), std::nullopt);
}

}  // namespace
}  // namespace lipmotion::survey
