#pragma once
// Requests and responses as plain values, so that every handler runs without sockets (tests and
// fuzzers call Api::Handle directly); the httplib adapter in serve.cc only copies them across.

#include <map>
#include <string>
#include <utility>
#include <vector>

namespace rlc {

struct HttpRequest {
  std::string method;  // "GET", "POST", "DELETE", ...
  std::string path;    // without the query string
  std::map<std::string, std::string> query;
  std::map<std::string, std::string> headers;  // names in lower case
  std::string body;
  std::string remote_address;  // the peer's IP address ("" in-process)
  // Who the request counts as for the per-client queue limit (AccessPolicy's ClientOf); "" is
  // nobody in particular: no per-client limit.
  std::string client;

  std::string Header(const std::string& lower_name) const {
    const auto it = headers.find(lower_name);
    return it == headers.end() ? std::string() : it->second;
  }
};

struct HttpResponse {
  int status = 200;
  std::string content_type = "application/json";
  std::string body;
  std::vector<std::pair<std::string, std::string>> headers;
};

}  // namespace rlc
