#pragma once
// The HTTP server of `rlc serve`: cpp-httplib's request parsing and routing, with the connection
// handling replaced so that slow or idle clients cannot starve it. httplib 0.11 restarts its read
// timeout with every line, bounds neither a request's whole time nor its header count, serves
// every connection on one of a fixed 8 threads, and drops pipelined requests. Here, per connection:
//
// - a deadline for the whole request (request line, headers and body: ConnectionLimits::
//   request_seconds) beside the timeout between two reads, and limits on the head's size and its
//   number of lines; a request that breaks one is answered 408 or 431 (when it got as far as a
//   request line) and the connection closed;
// - one read buffer for the connection's life, so that pipelined requests are answered in order;
// - a thread from a pool that grows up to max_connections; while connections wait for a thread,
//   connections idle between two requests are closed (they are the ones that can wait).

#include <atomic>
#include <cstddef>
#include <string>

#include <httplib.h>

namespace rlc {

struct ConnectionLimits {
  double request_seconds = 30.0;     // the whole request: line, headers and body
  double read_idle_seconds = 10.0;   // the longest pause between two reads within a request
  double keep_alive_seconds = 5.0;   // how long an idle connection waits for its next request
  double write_seconds = 30.0;       // the longest pause while writing a response
  std::size_t max_head_bytes = 64 << 10;  // request line and headers
  int max_header_lines = 100;
  int max_requests_per_connection = 100;
  int max_connections = 256;  // connections served at once; more wait for a thread
  int listen_backlog = 1024;   // connections not yet accepted (the kernel caps it at somaxconn)
};

// Why the request being read was given up ("" while nothing went wrong).
enum class ReadFailure { kNone, kDeadline, kIdle, kHeadTooLarge, kTooManyHeaderLines };

class HttpServer : public httplib::Server {
 public:
  explicit HttpServer(const ConnectionLimits& limits);
  ~HttpServer() override;

  const ConnectionLimits& limits() const { return limits_; }

  // bind_to_port with a listen backlog that holds a burst of connections: httplib's is 5, and a
  // connection beyond it waits for the client's SYN retry (1 s, then 3 s).
  bool Bind(const std::string& host, int port);

  // For handlers, on the thread that handles the request: close the connection once the response
  // is sent (a refusal that leaves the body unread), and why reading the request failed (the error
  // handler turns httplib's 400 into 408 or 431).
  static void CloseAfterResponse();
  static ReadFailure CurrentReadFailure();

 private:
  class Pool;
  bool process_and_close_socket(socket_t sock) override;

  const ConnectionLimits limits_;
  std::atomic<Pool*> pool_{nullptr};
};

}  // namespace rlc
