#pragma once
// Who may ask the service what, decided from a request's head before its body is read:
//
// - Host: only the names the server answers to (loopback names and the bound address by default;
//   more with --allowed-hosts), so that a page of another site whose name a DNS-rebinding attack
//   points at 127.0.0.1 cannot read or change anything. The public routes (Api::IsPublicRoute:
//   /healthz) answer any Host.
// - Cross-site requests: a state-changing request (POST, PUT, PATCH, DELETE) whose Origin is not
//   the server's own, or that the browser marks Sec-Fetch-Site cross-site or same-site, is refused.
// - The token (--token): every route but the public ones and the viewer's static files needs
//   "Authorization: Bearer <token>" (the scheme in any case, RFC 9110 section 11.1).
// - Bodies are JSON: a state-changing request with a body must say Content-Type:
//   application/json. The types a page can send cross-site without a preflight (text/plain, forms)
//   are thereby refused, whatever their text; a request without a body needs no type.
// - The announced body size (Content-Length) is at most the limit.

#include <cstddef>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "server/http_types.h"

namespace rlc {

struct AccessPolicy {
  // Host names in lower case, IPv6 addresses in brackets ("[::1]"); "*" allows any Host.
  std::vector<std::string> allowed_hosts;
  std::string token;  // "" = no token needed
  std::size_t max_body_bytes = 4u << 20;
};

// The names a server bound to `bind` answers to: localhost, 127.0.0.1, [::1], the bound address
// unless it is a wildcard, and the comma-separated names of `extra` (--allowed-hosts).
std::vector<std::string> AllowedHosts(const std::string& bind, const std::string& extra);

// The refusal of a request, from its head (method, path, headers; the body is not read yet), or
// nullopt when it may go on. Checked in this order: Host (403), cross-site (403), token (401),
// the body's media type (415, with Accept-Post), its announced size (413).
std::optional<HttpResponse> RefuseRequest(const AccessPolicy& policy, const HttpRequest& head);

// Who a request counts as for the per-client limit of queued jobs: its token when the server has
// one (every holder of the server's one token is one client), else its peer's address.
std::string ClientOf(const AccessPolicy& policy, const HttpRequest& request);

// Sent with every response: no content sniffing, no referrer, no framing, and a
// Content-Security-Policy that the viewer satisfies (its own scripts and styles only).
const std::vector<std::pair<std::string, std::string>>& SecurityHeaders();

// Constant-time comparison: the time taken does not depend on where the strings differ.
bool SameToken(const std::string& a, const std::string& b);

}  // namespace rlc
