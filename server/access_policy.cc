#include "server/access_policy.h"

#include <algorithm>
#include <cctype>

#include "server/api.h"
#include "server/problem_details.h"

namespace rlc {
namespace {

std::string Lower(std::string text) {
  std::transform(text.begin(), text.end(), text.begin(), [](unsigned char c) { return std::tolower(c); });
  return text;
}

std::string Trim(const std::string& text) {
  const std::size_t first = text.find_first_not_of(" \t");
  if (first == std::string::npos) return "";
  return text.substr(first, text.find_last_not_of(" \t") - first + 1);
}

bool IsDigits(const std::string& text) {
  return !text.empty() && std::all_of(text.begin(), text.end(), [](unsigned char c) { return std::isdigit(c); });
}

// "name[:port]" or "[v6]:port" split into the lower-case name and the port ("" if none); nullopt
// if it is neither.
std::optional<std::pair<std::string, std::string>> SplitHostPort(const std::string& text) {
  std::string name, port;
  if (!text.empty() && text[0] == '[') {
    const std::size_t close = text.find(']');
    if (close == std::string::npos) return std::nullopt;
    name = text.substr(0, close + 1);
    if (close + 1 < text.size()) {
      if (text[close + 1] != ':') return std::nullopt;
      port = text.substr(close + 2);
    }
  } else {
    const std::size_t colon = text.find(':');
    name = text.substr(0, colon);
    if (colon != std::string::npos) port = text.substr(colon + 1);
    if (port.find(':') != std::string::npos) return std::nullopt;
  }
  if (name.empty() || (!port.empty() && !IsDigits(port))) return std::nullopt;
  return std::make_pair(Lower(name), port);
}

bool IsUnsafe(const std::string& method) {
  return method != "GET" && method != "HEAD" && method != "OPTIONS";
}

// Whether the Origin a browser sent names this server, as the Host header does: the same scheme's
// host and port (a port left out is the scheme's default).
bool SameOrigin(const std::string& origin, const std::string& host) {
  const std::size_t scheme_end = origin.find("://");
  if (scheme_end == std::string::npos) return false;  // "null" (sandboxed pages, files) included
  const std::string scheme = Lower(origin.substr(0, scheme_end));
  const std::string default_port = scheme == "https" ? "443" : scheme == "http" ? "80" : "";
  const auto from = SplitHostPort(origin.substr(scheme_end + 3));
  const auto to = SplitHostPort(host);
  if (default_port.empty() || !from || !to) return false;
  return from->first == to->first &&
         (from->second.empty() ? default_port : from->second) == (to->second.empty() ? default_port : to->second);
}

HttpResponse Forbidden(const std::string& title, const std::string& detail, const std::string& path,
                       const std::string& header) {
  return ProblemResponse(403, title, detail, path, header);
}

std::optional<HttpResponse> RefuseHost(const AccessPolicy& policy, const HttpRequest& head) {
  const auto& allowed = policy.allowed_hosts;
  if (Api::IsPublicRoute(head.path) || std::find(allowed.begin(), allowed.end(), "*") != allowed.end()) {
    return std::nullopt;
  }
  const std::string host = head.Header("host");
  const auto name = SplitHostPort(host);
  if (name && std::find(allowed.begin(), allowed.end(), name->first) != allowed.end()) return std::nullopt;
  return Forbidden("Host not allowed",
                   host.empty() ? "the request has no Host header"
                                : "this server does not answer to the Host \"" + host +
                                      "\" (it answers to its loopback names and its address; more with --allowed-hosts)",
                   head.path, "Host");
}

std::optional<HttpResponse> RefuseCrossSite(const HttpRequest& head) {
  if (!IsUnsafe(head.method)) return std::nullopt;
  const std::string fetch_site = Lower(head.Header("sec-fetch-site"));
  if (fetch_site == "cross-site" || fetch_site == "same-site") {
    return Forbidden("Cross-site request", "a " + head.method + " from another site is refused (Sec-Fetch-Site: " +
                                               fetch_site + ")",
                     head.path, "Sec-Fetch-Site");
  }
  if (head.headers.count("origin") && !SameOrigin(head.Header("origin"), head.Header("host"))) {
    return Forbidden("Cross-site request",
                     "a " + head.method + " from the origin \"" + head.Header("origin") +
                         "\" is refused: only pages of this server may change its jobs",
                     head.path, "Origin");
  }
  return std::nullopt;
}

std::optional<HttpResponse> RefuseWithoutToken(const AccessPolicy& policy, const HttpRequest& head) {
  if (policy.token.empty() || Api::IsPublicRoute(head.path)) return std::nullopt;
  // The viewer's files are public (they hold no data), so that a browser can load the page and then
  // send the token with its API calls.
  const bool public_file = (head.method == "GET" || head.method == "HEAD") && head.path.rfind("/api/", 0) != 0 &&
                           head.path != "/readyz";
  if (public_file) return std::nullopt;
  const std::string given = Trim(head.Header("authorization"));
  const std::size_t space = given.find_first_of(" \t");
  if (space != std::string::npos && Lower(given.substr(0, space)) == "bearer" &&
      SameToken(Trim(given.substr(space)), policy.token)) {
    return std::nullopt;
  }
  HttpResponse r = ProblemResponse(401, "Unauthorized", "this server needs Authorization: Bearer <token>", head.path);
  r.headers.emplace_back("WWW-Authenticate", "Bearer");
  return r;
}

std::optional<HttpResponse> RefuseBody(const AccessPolicy& policy, const HttpRequest& head) {
  if (!IsUnsafe(head.method)) return std::nullopt;
  const std::string length = Trim(head.Header("content-length"));
  const bool has_body = head.headers.count("transfer-encoding") || (!length.empty() && length != "0");
  const std::string type = head.Header("content-type");
  const std::string media = Lower(Trim(type.substr(0, type.find(';'))));
  if ((has_body || !type.empty()) && media != "application/json") {
    HttpResponse r = ProblemResponse(415, "Unsupported media type",
                                     "send the body with Content-Type: application/json (got " +
                                         (type.empty() ? std::string("no Content-Type") : type) + ")",
                                     head.path, "Content-Type");
    r.headers.emplace_back("Accept-Post", "application/json");
    return r;
  }
  if (!length.empty() && !IsDigits(length)) {
    return ProblemResponse(400, "Bad request", "Content-Length must be a decimal number of bytes", head.path,
                           "Content-Length");
  }
  if (!length.empty() && (length.size() > 18 || std::stoull(length) > policy.max_body_bytes)) {
    return ProblemResponse(413, "Payload too large",
                           "the request body exceeds " + std::to_string(policy.max_body_bytes) + " bytes", head.path);
  }
  return std::nullopt;
}

}  // namespace

std::vector<std::string> AllowedHosts(const std::string& bind, const std::string& extra) {
  std::vector<std::string> hosts = {"localhost", "127.0.0.1", "[::1]"};
  const auto add = [&hosts](const std::string& name) {
    if (!name.empty() && std::find(hosts.begin(), hosts.end(), name) == hosts.end()) hosts.push_back(name);
  };
  const std::string address = Lower(bind);
  if (address != "0.0.0.0" && address != "::" && address != "[::]") {
    add(address.find(':') != std::string::npos && address[0] != '[' ? "[" + address + "]" : address);
  }
  for (std::size_t start = 0; start <= extra.size();) {
    const std::size_t comma = std::min(extra.find(',', start), extra.size());
    add(Lower(Trim(extra.substr(start, comma - start))));
    start = comma + 1;
  }
  return hosts;
}

std::optional<HttpResponse> RefuseRequest(const AccessPolicy& policy, const HttpRequest& head) {
  if (auto refusal = RefuseHost(policy, head)) return refusal;
  if (auto refusal = RefuseCrossSite(head)) return refusal;
  if (auto refusal = RefuseWithoutToken(policy, head)) return refusal;
  return RefuseBody(policy, head);
}

std::string ClientOf(const AccessPolicy& policy, const HttpRequest& request) {
  // A digest, not the token: the store keeps the key with every job.
  if (!policy.token.empty()) return "token:" + CanonicalHash(nlohmann::json(policy.token)).substr(0, 12);
  return "address:" + request.remote_address;
}

const std::vector<std::pair<std::string, std::string>>& SecurityHeaders() {
  static const std::vector<std::pair<std::string, std::string>> headers = {
      {"Content-Security-Policy",
       "default-src 'self'; img-src 'self' data: blob:; object-src 'none'; base-uri 'none'; form-action 'self'; "
       "frame-ancestors 'none'"},
      {"X-Content-Type-Options", "nosniff"},
      {"X-Frame-Options", "DENY"},
      {"Referrer-Policy", "no-referrer"},
  };
  return headers;
}

bool SameToken(const std::string& a, const std::string& b) {
  unsigned char diff = a.size() == b.size() ? 0 : 1;
  const std::size_t n = std::max(a.size(), b.size());
  for (std::size_t i = 0; i < n; ++i) {
    const unsigned char x = i < a.size() ? a[i] : 0;
    const unsigned char y = i < b.size() ? b[i] : 0;
    diff |= x ^ y;
  }
  return diff == 0;
}

}  // namespace rlc
