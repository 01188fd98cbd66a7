#include "server/problem_details.h"

namespace rlc {

HttpResponse JsonResponse(int status, const nlohmann::json& body) {
  HttpResponse r;
  r.status = status;
  r.body = body.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  return r;
}

HttpResponse ProblemResponse(int status, const std::string& title, const std::string& detail,
                             const std::string& instance, const std::string& pointer) {
  nlohmann::json body = {{"type", "about:blank"}, {"title", title}, {"status", status}, {"detail", detail},
                         {"instance", instance}};
  if (!pointer.empty() || title == "Invalid input") {
    body["errors"] = {{{"pointer", pointer}, {"detail", detail}}};
  }
  HttpResponse r = JsonResponse(status, body);
  r.content_type = "application/problem+json";
  return r;
}

HttpResponse LastResortResponse() noexcept {
  HttpResponse r;
  try {
    r.status = 500;
    r.content_type = "application/problem+json";
    r.body = R"({"type":"about:blank","title":"Internal error","status":500})";
  } catch (...) {
    // Out of memory for a 60-byte string: the status alone goes out.
  }
  return r;
}

}  // namespace rlc
