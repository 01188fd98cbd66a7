#include "server/http_server.h"

#include <arpa/inet.h>
#include <netdb.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace rlc {
namespace {

using Clock = std::chrono::steady_clock;

// Waits happen in slices of this length, so that a stopping server or a saturated pool is noticed.
constexpr auto kSlice = std::chrono::milliseconds(100);

int Milliseconds(Clock::duration d) {
  return static_cast<int>(std::max<long long>(0, std::chrono::duration_cast<std::chrono::milliseconds>(d).count()));
}

Clock::duration Seconds(double s) {
  return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
}

void Address(const sockaddr_storage& address, socklen_t length, std::string& ip, int& port) {
  char host[NI_MAXHOST], service[NI_MAXSERV];
  if (getnameinfo(reinterpret_cast<const sockaddr*>(&address), length, host, sizeof host, service, sizeof service,
                  NI_NUMERICHOST | NI_NUMERICSERV) == 0) {
    ip = host;
    port = std::atoi(service);
  }
}

// A connection's socket as httplib's Stream: one read buffer for the connection's life (pipelined
// requests stay in it), and the limits of the request being read.
class Connection : public httplib::Stream {
 public:
  Connection(socket_t sock, const ConnectionLimits& limits, const std::atomic<socket_t>& server_socket)
      : sock_(sock), limits_(limits), server_socket_(server_socket), buffer_(16 << 10) {}

  // Waits for the next request's first byte: true when one is there (or already buffered); false
  // after the keep-alive time, on EOF, when the server stops, or, for a connection idle after a
  // request (not a new one), when `shed()` says to make room.
  bool WaitForRequest(bool idle, const std::function<bool()>& shed) {
    if (begin_ < end_) return true;
    const auto until = Clock::now() + Seconds(limits_.keep_alive_seconds);
    while (Running()) {
      const auto left = until - Clock::now();
      if (left <= Clock::duration::zero()) return false;
      const bool make_room = idle && shed();
      const int ready = Poll(POLLIN, make_room ? Clock::duration::zero() : std::min<Clock::duration>(left, kSlice));
      if (ready < 0) return false;
      if (ready > 0) return Fill() > 0;
      if (make_room) return false;
    }
    return false;
  }

  void StartRequest() {
    deadline_ = Clock::now() + Seconds(limits_.request_seconds);
    in_head_ = true;
    head_bytes_ = 0;
    head_lines_ = 0;
    line_bytes_ = 0;
    failure_ = ReadFailure::kNone;
    close_after_response_ = false;
  }
  ReadFailure failure() const { return failure_; }
  void CloseAfterResponse() { close_after_response_ = true; }
  bool close_after_response() const { return close_after_response_; }

  bool is_readable() const override { return begin_ < end_ || WaitReadable(); }
  bool is_writable() const override { return Poll(POLLOUT, Seconds(limits_.write_seconds)) > 0; }

  ssize_t read(char* ptr, size_t size) override {
    if (failure_ != ReadFailure::kNone) return -1;
    if (begin_ == end_) {
      if (!WaitReadable()) return -1;
      const ssize_t n = Fill();
      if (n <= 0) return n;
    }
    std::size_t n = std::min(size, end_ - begin_);
    if (in_head_) n = TakeHead(n);
    if (failure_ != ReadFailure::kNone) return -1;
    std::copy(buffer_.data() + begin_, buffer_.data() + begin_ + n, ptr);
    begin_ += n;
    return static_cast<ssize_t>(n);
  }

  ssize_t write(const char* ptr, size_t size) override {
    if (Poll(POLLOUT, Seconds(limits_.write_seconds)) <= 0) return -1;
    for (;;) {
      const ssize_t n = send(sock_, ptr, size, MSG_NOSIGNAL);
      if (n >= 0 || errno != EINTR) return n;
    }
  }

  void get_remote_ip_and_port(std::string& ip, int& port) const override {
    sockaddr_storage address{};
    socklen_t length = sizeof address;
    if (getpeername(sock_, reinterpret_cast<sockaddr*>(&address), &length) == 0) Address(address, length, ip, port);
  }
  void get_local_ip_and_port(std::string& ip, int& port) const override {
    sockaddr_storage address{};
    socklen_t length = sizeof address;
    if (getsockname(sock_, reinterpret_cast<sockaddr*>(&address), &length) == 0) Address(address, length, ip, port);
  }
  socket_t socket() const override { return sock_; }

  // Closes the connection. After a refusal that left a body or a head unread, the unread bytes are
  // read and dropped for a moment first: closing a socket with unread data sends a reset, which can
  // reach the client before it has read the response.
  void Close(bool drain) {
    if (drain) {
      shutdown(sock_, SHUT_WR);
      const auto until = Clock::now() + std::chrono::seconds(2);
      char sink[16 << 10];
      while (Clock::now() < until && Poll(POLLIN, until - Clock::now()) > 0 &&
             recv(sock_, sink, sizeof sink, 0) > 0) {
      }
    }
    shutdown(sock_, SHUT_RDWR);
    close(sock_);
  }

 private:
  bool Running() const { return server_socket_ != INVALID_SOCKET; }

  // poll() for `events` for at most `timeout`, in slices (so that a stopping server is noticed):
  // > 0 ready, 0 timed out, < 0 error or stopping.
  int Poll(short events, Clock::duration timeout) const {
    const auto until = Clock::now() + timeout;
    for (;;) {
      if (!Running()) return -1;
      const auto left = until - Clock::now();
      pollfd fd{sock_, events, 0};
      const int ready = poll(&fd, 1, Milliseconds(std::min<Clock::duration>(left, kSlice)));
      if (ready < 0 && errno == EINTR) continue;
      if (ready != 0) return ready < 0 ? -1 : 1;
      if (left <= kSlice) return 0;
    }
  }

  // Within the request's deadline and the pause allowed between two reads.
  bool WaitReadable() const {
    const auto now = Clock::now();
    const Clock::duration pause = Seconds(limits_.read_idle_seconds);
    if (now >= deadline_) {
      failure_ = ReadFailure::kDeadline;
      return false;
    }
    const bool deadline_first = deadline_ - now <= pause;
    if (Poll(POLLIN, deadline_first ? deadline_ - now : pause) > 0) return true;
    if (failure_ == ReadFailure::kNone) failure_ = deadline_first ? ReadFailure::kDeadline : ReadFailure::kIdle;
    return false;
  }

  ssize_t Fill() {
    begin_ = end_ = 0;
    for (;;) {
      const ssize_t n = recv(sock_, buffer_.data(), buffer_.size(), 0);
      if (n >= 0) {
        end_ = static_cast<std::size_t>(n);
        return n;
      }
      if (errno != EINTR) return -1;
    }
  }

  // Of the next `n` buffered bytes, how many belong to the head (all, or up to its blank line),
  // counting them against the head's limits.
  std::size_t TakeHead(std::size_t n) {
    for (std::size_t i = 0; i < n; ++i) {
      const char c = buffer_[begin_ + i];
      ++line_bytes_;
      if (++head_bytes_ > limits_.max_head_bytes) {
        failure_ = ReadFailure::kHeadTooLarge;
        return 0;
      }
      if (c != '\n') continue;
      // The blank line that ends the head ("\r\n" after the request line and the headers).
      if (head_lines_ > 0 && line_bytes_ == 2 && buffer_[begin_ + i - 1] == '\r') {
        in_head_ = false;
        return i + 1;
      }
      line_bytes_ = 0;
      if (++head_lines_ > limits_.max_header_lines + 1) {
        failure_ = ReadFailure::kTooManyHeaderLines;
        return 0;
      }
    }
    return n;
  }

  const socket_t sock_;
  const ConnectionLimits& limits_;
  const std::atomic<socket_t>& server_socket_;
  std::vector<char> buffer_;
  std::size_t begin_ = 0, end_ = 0;
  // The request being read.
  Clock::time_point deadline_ = Clock::time_point::max();
  bool in_head_ = false;
  std::size_t head_bytes_ = 0, line_bytes_ = 0;
  int head_lines_ = 0;
  mutable ReadFailure failure_ = ReadFailure::kNone;  // set by the const waits, too
  bool close_after_response_ = false;
};

thread_local Connection* t_connection = nullptr;

}  // namespace

// Threads for connections, started as connections need them, up to a maximum; beyond it,
// connections wait in order.
class HttpServer::Pool : public httplib::TaskQueue {
 public:
  explicit Pool(int max_threads) : max_threads_(std::max(1, max_threads)) {}

  void enqueue(std::function<void()> fn) override {
    std::lock_guard lock(mutex_);
    jobs_.push_back(std::move(fn));
    if (static_cast<std::size_t>(idle_) < jobs_.size() && static_cast<int>(threads_.size()) < max_threads_) {
      threads_.emplace_back([this] { Run(); });
      ++idle_;  // counted from its start, so that it is not taken for a shortage
    }
    waiting_ = jobs_.size() > static_cast<std::size_t>(idle_);
    ready_.notify_one();
  }

  void shutdown() override {
    {
      std::lock_guard lock(mutex_);
      stopping_ = true;
    }
    ready_.notify_all();
    for (std::thread& t : threads_) t.join();
  }

  // Connections are waiting for a thread.
  bool Saturated() const { return waiting_; }

 private:
  void Run() {
    std::unique_lock lock(mutex_);
    for (;;) {
      ready_.wait(lock, [this] { return stopping_ || !jobs_.empty(); });
      if (jobs_.empty()) return;  // stopping, with nothing left to serve
      std::function<void()> job = std::move(jobs_.front());
      jobs_.pop_front();
      --idle_;
      waiting_ = jobs_.size() > static_cast<std::size_t>(idle_);
      lock.unlock();
      job();
      job = nullptr;
      lock.lock();
      ++idle_;
      waiting_ = jobs_.size() > static_cast<std::size_t>(idle_);
    }
  }

  const int max_threads_;
  std::mutex mutex_;
  std::condition_variable ready_;
  std::deque<std::function<void()>> jobs_;
  std::vector<std::thread> threads_;
  int idle_ = 0;
  bool stopping_ = false;
  std::atomic<bool> waiting_{false};
};

HttpServer::HttpServer(const ConnectionLimits& limits) : limits_(limits) {
  new_task_queue = [this] {
    Pool* pool = new Pool(limits_.max_connections);
    pool_ = pool;
    return pool;
  };
}

HttpServer::~HttpServer() = default;

bool HttpServer::Bind(const std::string& host, int port) {
  if (!bind_to_port(host, port)) return false;
  // listen() again on a listening socket sets its backlog.
  return ::listen(svr_sock_, limits_.listen_backlog) == 0;
}

void HttpServer::CloseAfterResponse() {
  if (t_connection != nullptr) t_connection->CloseAfterResponse();
}

ReadFailure HttpServer::CurrentReadFailure() {
  return t_connection != nullptr ? t_connection->failure() : ReadFailure::kNone;
}

bool HttpServer::process_and_close_socket(socket_t sock) {
  Connection connection(sock, limits_, svr_sock_);
  t_connection = &connection;
  const auto shed = [this] {
    const Pool* pool = pool_;
    return pool != nullptr && pool->Saturated();
  };
  bool ok = true, drain = false;
  for (int served = 0; served < limits_.max_requests_per_connection; ++served) {
    if (!connection.WaitForRequest(served > 0, shed)) break;
    connection.StartRequest();
    bool closed_by_client = false;
    const bool last = served + 1 == limits_.max_requests_per_connection;
    ok = process_request(connection, last, closed_by_client, nullptr);
    drain = connection.close_after_response() || connection.failure() != ReadFailure::kNone;
    if (!ok || closed_by_client || drain) break;
  }
  t_connection = nullptr;
  connection.Close(drain);
  return ok;
}

}  // namespace rlc
