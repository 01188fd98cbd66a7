// Who may ask the service what (server/access_policy.h), decided from a request's head: the Host
// allow-list, cross-site requests, the token, the body's media type and size. Table-driven, without
// sockets; the service suite sends a few of these over the wire.

#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "server/access_policy.h"

namespace rlc {
namespace {

using nlohmann::json;

struct Case {
  std::string name;
  std::string method;
  std::string path;
  std::map<std::string, std::string> headers;  // lower-case names, as HttpRequest has them
  int status;                                  // 0: allowed
  std::string pointer = "";                    // errors[0].pointer of the refusal ("" = none)
};

HttpRequest Head(const Case& c) {
  HttpRequest r;
  r.method = c.method;
  r.path = c.path;
  r.headers = c.headers;
  return r;
}

void ExpectRefusals(const AccessPolicy& policy, const std::vector<Case>& cases) {
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const std::optional<HttpResponse> refusal = RefuseRequest(policy, Head(c));
    if (c.status == 0) {
      EXPECT_FALSE(refusal.has_value()) << refusal->body;
      continue;
    }
    ASSERT_TRUE(refusal.has_value()) << "allowed";
    EXPECT_EQ(refusal->status, c.status) << refusal->body;
    EXPECT_EQ(refusal->content_type, "application/problem+json");
    const json body = json::parse(refusal->body);
    EXPECT_EQ(body.at("status"), c.status);
    EXPECT_FALSE(body.value("detail", "").empty());
    if (!c.pointer.empty()) {
      EXPECT_EQ(body.at("errors").at(0).at("pointer"), c.pointer) << refusal->body;
    }
  }
}

const std::map<std::string, std::string> kJson = {{"host", "127.0.0.1:8080"}, {"content-type", "application/json"},
                                                  {"content-length", "2"}};

std::map<std::string, std::string> With(std::map<std::string, std::string> base,
                                        const std::map<std::string, std::string>& more) {
  for (const auto& [k, v] : more) base[k] = v;
  return base;
}
std::map<std::string, std::string> Without(std::map<std::string, std::string> base, const std::string& name) {
  base.erase(name);
  return base;
}

TEST(AccessPolicyTest, TheHostMustBeOneTheServerAnswersTo) {
  const AccessPolicy policy{AllowedHosts("127.0.0.1", "rlc.lab, Other.Example"), "", 4u << 20};
  ExpectRefusals(policy, {
      {"loopback address", "GET", "/api/v1/solves", {{"host", "127.0.0.1:8080"}}, 0},
      {"localhost", "GET", "/api/v1/solves", {{"host", "localhost:8080"}}, 0},
      {"localhost without a port", "GET", "/", {{"host", "localhost"}}, 0},
      {"upper case", "GET", "/", {{"host", "LOCALHOST:9"}}, 0},
      {"IPv6 loopback", "GET", "/", {{"host", "[::1]:8080"}}, 0},
      {"an added name", "GET", "/", {{"host", "rlc.lab"}}, 0},
      {"an added name, written in capitals", "GET", "/", {{"host", "other.example:443"}}, 0},
      {"DNS rebinding", "GET", "/api/v1/solves", {{"host", "evil.example:8080"}}, 403, "Host"},
      {"a name that starts like an allowed one", "GET", "/", {{"host", "localhost.evil.example"}}, 403, "Host"},
      {"a subdomain of an added name", "GET", "/", {{"host", "x.rlc.lab"}}, 403, "Host"},
      {"no Host", "GET", "/api/v1/solves", {}, 403, "Host"},
      {"empty Host", "GET", "/", {{"host", ""}}, 403, "Host"},
      {"two ports", "GET", "/", {{"host", "localhost:80:80"}}, 403, "Host"},
      {"a port that is not a number", "GET", "/", {{"host", "localhost:x"}}, 403, "Host"},
      {"an unclosed IPv6 address", "GET", "/", {{"host", "[::1"}}, 403, "Host"},
      {"user info", "GET", "/", {{"host", "evil@localhost"}}, 403, "Host"},
      {"a static file, too", "GET", "/index.html", {{"host", "evil.example"}}, 403, "Host"},
      {"a submission, too", "POST", "/api/v1/solves", With(kJson, {{"host", "evil.example:8080"}}), 403, "Host"},
      {"liveness answers any Host", "GET", "/healthz", {{"host", "evil.example"}}, 0},
  });
}

TEST(AccessPolicyTest, DefaultHostsAreLoopbackAndTheBoundAddress) {
  EXPECT_EQ(AllowedHosts("127.0.0.1", ""), (std::vector<std::string>{"localhost", "127.0.0.1", "[::1]"}));
  EXPECT_EQ(AllowedHosts("0.0.0.0", ""), (std::vector<std::string>{"localhost", "127.0.0.1", "[::1]"}));
  EXPECT_EQ(AllowedHosts("::", "a,,B "), (std::vector<std::string>{"localhost", "127.0.0.1", "[::1]", "a", "b"}));
  EXPECT_EQ(AllowedHosts("192.0.2.7", ""), (std::vector<std::string>{"localhost", "127.0.0.1", "[::1]", "192.0.2.7"}));
  EXPECT_EQ(AllowedHosts("fe80::1", "").back(), "[fe80::1]");
  // "*": any Host (a proxy in front checks it).
  const AccessPolicy any{AllowedHosts("0.0.0.0", "*"), "", 4u << 20};
  ExpectRefusals(any, {{"any name", "GET", "/", {{"host", "whatever.example"}}, 0}});
}

TEST(AccessPolicyTest, StateChangingRequestsFromOtherSitesAreRefused) {
  const AccessPolicy policy{AllowedHosts("127.0.0.1", ""), "", 4u << 20};
  ExpectRefusals(policy, {
      {"curl (no Origin)", "POST", "/api/v1/solves", kJson, 0},
      {"the viewer (same origin)", "POST", "/api/v1/solves",
       With(kJson, {{"origin", "http://127.0.0.1:8080"}, {"sec-fetch-site", "same-origin"}}), 0},
      {"same origin, default port", "POST", "/api/v1/solves", With(kJson, {{"host", "localhost"}, {"origin", "http://localhost"}}), 0},
      {"same origin, explicit default port", "POST", "/api/v1/solves",
       With(kJson, {{"host", "localhost"}, {"origin", "http://localhost:80"}}), 0},
      {"a user's own navigation", "POST", "/api/v1/solves", With(kJson, {{"sec-fetch-site", "none"}}), 0},
      {"another site", "POST", "/api/v1/solves", With(kJson, {{"origin", "http://evil.example"}}), 403, "Origin"},
      {"another port of this host", "POST", "/api/v1/solves", With(kJson, {{"origin", "http://127.0.0.1:3000"}}), 403, "Origin"},
      {"another name of this host", "POST", "/api/v1/solves", With(kJson, {{"origin", "http://localhost:8080"}}), 403, "Origin"},
      {"https on the same port", "POST", "/api/v1/solves", With(kJson, {{"origin", "https://127.0.0.1:8080"}}), 0},
      {"a sandboxed page or a file", "POST", "/api/v1/solves", With(kJson, {{"origin", "null"}}), 403, "Origin"},
      {"a cancel from a form on another site", "POST", "/api/v1/solves/0123456789abcdef/cancel",
       {{"host", "127.0.0.1:8080"}, {"origin", "http://evil.example"}}, 403, "Origin"},
      {"a delete from another site", "DELETE", "/api/v1/solves/0123456789abcdef",
       {{"host", "127.0.0.1:8080"}, {"origin", "http://evil.example"}}, 403, "Origin"},
      {"marked cross-site", "POST", "/api/v1/solves", With(kJson, {{"sec-fetch-site", "cross-site"}}), 403, "Sec-Fetch-Site"},
      {"marked same-site (another port)", "POST", "/api/v1/solves", With(kJson, {{"sec-fetch-site", "same-site"}}), 403,
       "Sec-Fetch-Site"},
      {"reads from anywhere are the browser's to stop", "GET", "/api/v1/solves",
       {{"host", "127.0.0.1:8080"}, {"origin", "http://evil.example"}, {"sec-fetch-site", "cross-site"}}, 0},
  });
}

TEST(AccessPolicyTest, BodiesMustBeJsonAndWithinTheLimit) {
  const AccessPolicy policy{AllowedHosts("127.0.0.1", ""), "", 1000};
  const std::map<std::string, std::string> host = {{"host", "127.0.0.1:8080"}};
  ExpectRefusals(policy, {
      {"JSON", "POST", "/api/v1/solves", kJson, 0},
      {"JSON with a charset", "POST", "/api/v1/solves", With(kJson, {{"content-type", "application/json; charset=utf-8"}}), 0},
      {"JSON in capitals", "POST", "/api/v1/solves", With(kJson, {{"content-type", "Application/JSON"}}), 0},
      {"no body, no type (curl -X POST .../cancel)", "POST", "/api/v1/solves/0123456789abcdef/cancel", host, 0},
      {"an empty body, no type", "POST", "/api/v1/solves/0123456789abcdef/cancel",
       With(host, {{"content-length", "0"}}), 0},
      {"a DELETE", "DELETE", "/api/v1/solves/0123456789abcdef", host, 0},
      {"curl --data (a form)", "POST", "/api/v1/solves",
       With(kJson, {{"content-type", "application/x-www-form-urlencoded"}}), 415, "Content-Type"},
      {"text/plain (a page's fetch without preflight)", "POST", "/api/v1/solves",
       With(kJson, {{"content-type", "text/plain;charset=UTF-8"}}), 415, "Content-Type"},
      {"multipart", "POST", "/api/v1/sweeps", With(kJson, {{"content-type", "multipart/form-data; boundary=x"}}), 415,
       "Content-Type"},
      {"a type that merely contains json", "POST", "/api/v1/solves",
       With(kJson, {{"content-type", "text/plain; x=application/json"}}), 415, "Content-Type"},
      {"problem+json", "POST", "/api/v1/solves", With(kJson, {{"content-type", "application/problem+json"}}), 415,
       "Content-Type"},
      {"a body without a type", "POST", "/api/v1/solves", Without(kJson, "content-type"), 415, "Content-Type"},
      {"chunked without a type", "POST", "/api/v1/solves", With(host, {{"transfer-encoding", "chunked"}}), 415,
       "Content-Type"},
      {"a form type on an empty cancel (an HTML form)", "POST", "/api/v1/solves/0123456789abcdef/cancel",
       With(host, {{"content-type", "application/x-www-form-urlencoded"}, {"content-length", "0"}}), 415, "Content-Type"},
      {"at the limit", "POST", "/api/v1/solves", With(kJson, {{"content-length", "1000"}}), 0},
      {"above the limit", "POST", "/api/v1/solves", With(kJson, {{"content-length", "1001"}}), 413},
      {"a length beyond any integer", "POST", "/api/v1/solves", With(kJson, {{"content-length", std::string(40, '9')}}), 413},
      {"a length that is not a number", "POST", "/api/v1/solves", With(kJson, {{"content-length", "12x"}}), 400,
       "Content-Length"},
      {"a GET's type is not checked", "GET", "/api/v1/solves", With(host, {{"content-type", "text/plain"}}), 0},
  });
  const std::optional<HttpResponse> refusal =
      RefuseRequest(policy, Head({"", "POST", "/api/v1/solves", With(kJson, {{"content-type", "text/plain"}}), 0}));
  ASSERT_TRUE(refusal.has_value());
  bool accept_post = false;
  for (const auto& [k, v] : refusal->headers) accept_post = accept_post || (k == "Accept-Post" && v == "application/json");
  EXPECT_TRUE(accept_post);
  EXPECT_NE(refusal->body.find("application/json"), std::string::npos) << refusal->body;
  EXPECT_NE(refusal->body.find("(got text/plain)"), std::string::npos) << refusal->body;
}

TEST(AccessPolicyTest, TheTokenIsABearerTokenWithTheSchemeInAnyCase) {
  const AccessPolicy policy{AllowedHosts("127.0.0.1", ""), "s3cret", 4u << 20};
  const std::map<std::string, std::string> host = {{"host", "127.0.0.1:8080"}};
  ExpectRefusals(policy, {
      {"Bearer", "GET", "/api/v1/solves", With(host, {{"authorization", "Bearer s3cret"}}), 0},
      {"bearer", "GET", "/api/v1/solves", With(host, {{"authorization", "bearer s3cret"}}), 0},
      {"BEARER", "GET", "/api/v1/solves", With(host, {{"authorization", "BEARER s3cret"}}), 0},
      {"more than one space", "GET", "/api/v1/solves", With(host, {{"authorization", "Bearer   s3cret"}}), 0},
      {"a tab", "GET", "/api/v1/solves", With(host, {{"authorization", "Bearer\ts3cret"}}), 0},
      {"none", "GET", "/api/v1/solves", host, 401},
      {"another token", "GET", "/api/v1/solves", With(host, {{"authorization", "Bearer s3cre"}}), 401},
      {"a longer token", "GET", "/api/v1/solves", With(host, {{"authorization", "Bearer s3cretx"}}), 401},
      {"the token in another case", "GET", "/api/v1/solves", With(host, {{"authorization", "Bearer S3CRET"}}), 401},
      {"no scheme", "GET", "/api/v1/solves", With(host, {{"authorization", "s3cret"}}), 401},
      {"another scheme", "GET", "/api/v1/solves", With(host, {{"authorization", "Basic s3cret"}}), 401},
      {"a scheme glued to the token", "GET", "/api/v1/solves", With(host, {{"authorization", "Bearers3cret"}}), 401},
      {"the scheme alone", "GET", "/api/v1/solves", With(host, {{"authorization", "Bearer"}}), 401},
      {"readiness needs it", "GET", "/readyz", host, 401},
      {"a submission needs it", "POST", "/api/v1/solves", kJson, 401},
      {"liveness does not", "GET", "/healthz", host, 0},
      {"the viewer's files do not", "GET", "/js/app.js", host, 0},
      {"a cross-site POST is refused before the token is asked for", "POST", "/api/v1/solves",
       With(kJson, {{"origin", "http://evil.example"}}), 403},
  });
}

TEST(AccessPolicyTest, ClientsAreTheirTokenElseTheirAddress) {
  HttpRequest a, b;
  a.remote_address = "192.0.2.1";
  b.remote_address = "192.0.2.2";
  const AccessPolicy open{AllowedHosts("127.0.0.1", ""), "", 4u << 20};
  EXPECT_EQ(ClientOf(open, a), "address:192.0.2.1");
  EXPECT_NE(ClientOf(open, a), ClientOf(open, b));
  const AccessPolicy with_token{AllowedHosts("127.0.0.1", ""), "s3cret", 4u << 20};
  EXPECT_EQ(ClientOf(with_token, a), ClientOf(with_token, b));
  EXPECT_EQ(ClientOf(with_token, a).rfind("token:", 0), 0u);
  EXPECT_EQ(ClientOf(with_token, a).find("s3cret"), std::string::npos) << "the token itself is not stored";
}

TEST(AccessPolicyTest, SecurityHeadersForbidFramingSniffingAndForeignScripts) {
  std::map<std::string, std::string> headers(SecurityHeaders().begin(), SecurityHeaders().end());
  EXPECT_EQ(headers["X-Content-Type-Options"], "nosniff");
  EXPECT_EQ(headers["Referrer-Policy"], "no-referrer");
  const std::string csp = headers["Content-Security-Policy"];
  EXPECT_NE(csp.find("default-src 'self'"), std::string::npos);
  EXPECT_NE(csp.find("frame-ancestors 'none'"), std::string::npos);
  EXPECT_EQ(csp.find("unsafe-inline"), std::string::npos);
  EXPECT_EQ(csp.find("unsafe-eval"), std::string::npos);
}

}  // namespace
}  // namespace rlc
