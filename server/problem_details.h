#pragma once
// RFC 9457 problem details: the one builder of every error response the service sends (the API's,
// the access checks', and the errors the HTTP layer answers itself).

#include <string>

#include <nlohmann/json.hpp>

#include "server/http_types.h"

namespace rlc {

// A JSON response; bytes that are not UTF-8 (paths and parser messages echo the network's) are
// replaced, so that dumping never throws.
HttpResponse JsonResponse(int status, const nlohmann::json& body);

// application/problem+json with type about:blank. A non-empty `pointer` (a JSON pointer into the
// request body, a header name or "?query") goes to errors[]; so does "" for "Invalid input" (the
// body as a whole).
HttpResponse ProblemResponse(int status, const std::string& title, const std::string& detail,
                             const std::string& instance, const std::string& pointer = "");

// The 500 to send when even building a problem failed (memory): a constant, never throws.
HttpResponse LastResortResponse() noexcept;

}  // namespace rlc
