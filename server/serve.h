#pragma once
// `rlc serve`: the HTTP server (cpp-httplib threads) over the job store (SQLite or PostgreSQL), and a supervisor that
// keeps W worker processes (`rlc worker`) alive. SIGTERM/SIGINT: stop accepting, let workers
// finish or re-queue their jobs, exit 0.

#include <string>

#include "server/api.h"
#include "server/http_server.h"
#include "server/worker.h"

namespace rlc {

struct ServeOptions {
  std::string bind = "127.0.0.1";
  int port = 8080;
  std::string store = "data/rlc.db";  // an SQLite file or a postgres:// URL (OpenJobStore)
  int workers = 0;  // 0: one per core
  std::string static_dir = "static";
  std::string self_executable;  // to start workers with
  ApiLimits limits;
  WorkerOptions worker;
  std::string token;  // when set, every route but /healthz needs "Authorization: Bearer <token>"
  // Comma-separated host names to answer to beside the loopback names and the bound address
  // (AccessPolicy); "*": any.
  std::string allowed_hosts;
  ConnectionLimits connections;
};

int RunServe(const ServeOptions& options);

}  // namespace rlc
