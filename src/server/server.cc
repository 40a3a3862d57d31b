// The HTTP transport of the service: xmlrpc-c's Abyss HTTP engine serving connections that dlppf
// accepts itself, so that every connection is bounded before Abyss reads a byte of it.
//
// Abyss's own accept loop (ServerRun) has no per-client cap, and its read timeout is per read: a
// client that trickles a byte a second never times out, so 49 such connections starved every other
// client. Here:
//   - dlppf binds and listens (loopback unless told otherwise; port 0 picks a free port) and
//   accepts;
//     a connection that finds `threads` connections being served, or its client address holding
//     `max_conn_per_address`, waits unread for up to 1 s for a slot (a client reconnecting right
//     after its last answer finds the slot that connection is giving back), then gets 503;
//   - each connection runs in a thread of its own: it peeks until the whole header block is there
//     (408 past the header deadline, 431 beyond 4000 bytes, 400 for a request line or header line that
//     breaks RFC 9112's syntax, all without Abyss), then goes through Abyss's ServerRunChannel (one
//     request per connection: Abyss answers with "Connection: close", which xmlrpc clients follow);
//   - a watchdog gives every connection deadlines: the request line and headers within
//     header_timeout_s, the body at min_body_rate bytes/s, the response read at the same rate, and
//     shuts the socket down when one passes, whatever Abyss is waiting for;
//   - a request handler that runs before xmlrpc-c's checks the token (any non-loopback bind has
//     one), Transfer-Encoding and Content-Length (above the cap: 413 before the body is read);
//   - the call processor runs PipelineService::HandleXml, whose pre-scan refuses DOCTYPEs and deep
//     nesting before xmlrpc-c parses anything;
//   - SIGPIPE is ignored process-wide: a client that hangs up makes the write fail, and Abyss ends
//     that connection;
//   - stopped by the `shutdown` method or by SIGTERM / SIGINT.
#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <pthread.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>
#include <xmlrpc-c/abyss.h>
#include <xmlrpc-c/base.h>
#include <xmlrpc-c/server_abyss.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <string_view>
#include <thread>
#include <vector>
#include <xmlrpc-c/base64.hpp>

#include "src/core/error.h"
#include "src/server/service.h"

namespace dlppf {

namespace {

using Clock = std::chrono::steady_clock;

bool ParseIpv4(const std::string& s, in_addr* a) { return inet_pton(AF_INET, s.c_str(), a) == 1; }

// Constant-time comparison: the time a wrong token takes does not tell how much of it was right.
bool SameSecret(const std::string& a, const std::string& b) {
  unsigned char diff = static_cast<unsigned char>(a.size() != b.size());
  for (size_t i = 0; i < a.size(); ++i)
    diff |= static_cast<unsigned char>(a[i] ^ b[i % std::max<size_t>(b.size(), 1)]);
  return diff == 0;
}

}  // namespace

bool IsLoopbackAddress(const std::string& ipv4) {
  in_addr a;
  return ParseIpv4(ipv4, &a) && (ntohl(a.s_addr) >> 24) == 127;
}

std::string ServerOptions::Check() const {
  in_addr a;
  if (!ParseIpv4(bind, &a))
    return "bind must be an IPv4 address (e.g. 127.0.0.1), got '" + bind + "'";
  if (port < 0 || port > 65535) return "port must be in [0, 65535]";
  if (max_request_bytes < 1024 || max_request_bytes > (size_t{1} << 30))
    return "max_request_bytes must be in [1 KiB, 1 GiB]";
  if (threads < 1 || threads > 256) return "threads must be in [1, 256]";
  if (max_conn_per_address < 1 || max_conn_per_address > threads)
    return "max_conn_per_address must be in [1, threads]";
  if (!(header_timeout_s >= 0.1 && header_timeout_s <= 600))
    return "header_timeout_s must be in [0.1, 600]";
  if (!(min_body_rate >= 1024 && std::isfinite(min_body_rate)))
    return "min_body_rate must be at least 1024 bytes/s";
  if (!token.empty()) {
    if (token.size() < 16 || token.size() > 256) return "the token must have 16 to 256 characters";
    for (const char c : token)
      if (c < 0x21 || c > 0x7e) return "the token must be printable ASCII without spaces";
  }
  if (token.empty() && !IsLoopbackAddress(bind))
    return "binding to " + bind +
           " (not loopback) needs a token (--token-file): anyone who reaches the port could move "
           "the robot";
  return "";
}

bool TokenAccepted(const std::string& authorization, const std::string& token) {
  if (token.empty()) return true;
  auto starts = [&](const char* scheme) {
    const size_t n = std::strlen(scheme);
    return authorization.size() > n && strncasecmp(authorization.c_str(), scheme, n) == 0;
  };
  if (starts("Bearer ")) {
    std::string given = authorization.substr(7);
    given.erase(0, given.find_first_not_of(' '));
    return SameSecret(given, token);
  }
  if (starts("Basic ")) {
    std::string b64 = authorization.substr(6);
    b64.erase(0, b64.find_first_not_of(' '));
    if (b64.empty() || b64.size() > 1024 ||
        b64.find_first_not_of(
            "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/=") !=
            std::string::npos)
      return false;
    std::vector<unsigned char> bytes;
    try {
      bytes = xmlrpc_c::bytesFromBase64(b64);
    } catch (const std::exception&) {
      return false;
    }
    const std::string user_pass(bytes.begin(), bytes.end());
    const size_t colon =
        user_pass.find(':');  // RFC 7617: the user id has no colon, the password may
    return colon != std::string::npos && SameSecret(user_pass.substr(colon + 1), token);
  }
  return false;
}

namespace {

struct Conn {
  int fd = -1;
  std::string peer;               // "address:port", for the log
  uint32_t address = 0;           // the client address the per-address cap counts
  Clock::time_point deadline;     // the watchdog cuts the connection after this
  const char* phase = "headers";  // what the deadline is for (the log says it)
  bool refused = false;           // the gate answered: the body may be unread (drained)
  bool cut = false;
};

thread_local Conn* current_conn = nullptr;  // the connection this Abyss thread serves

class Transport {
 public:
  Transport(XmlRpcService* service, const ServerOptions& options, ServerCounters* counters)
      : service_(service), options_(options), counters_(counters) {}

  void Log(const std::string& line) {
    std::lock_guard<std::mutex> l(log_mutex_);
    std::fprintf(stderr, "%s: %s\n", options_.log_name.c_str(), line.c_str());
    std::fflush(stderr);
  }

  void SetDeadline(double seconds, const char* phase) {
    std::lock_guard<std::mutex> l(mutex_);
    if (!current_conn) return;
    current_conn->deadline = seconds < 0
                                 ? Clock::time_point::max()
                                 : Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                                      std::chrono::duration<double>(seconds));
    current_conn->phase = phase;
  }

  // Abyss request handler, run before xmlrpc-c's (Abyss tries handlers last-added first): the
  // token, then the body's framing and size, all before a byte of the body is read.
  static void Gate(void* self_ptr, TSession* session, abyss_bool* handled) {
    Transport* self = static_cast<Transport*>(self_ptr);
    *handled = false;
    const TRequestInfo* info = nullptr;
    SessionGetRequestInfo(session, &info);
    const std::string peer = current_conn ? current_conn->peer : "?";
    auto refuse = [&](uint16_t status, const std::string& why) {
      {
        std::lock_guard<std::mutex> l(self->mutex_);
        if (current_conn) current_conn->refused = true;
      }
      ResponseStatus(session, status);
      if (status == 401) ResponseAddField(session, "WWW-Authenticate", "Basic realm=\"dlppf\"");
      ResponseError2(session, why.c_str());
      *handled = true;
    };
    if (!self->options_.token.empty()) {
      const char* auth = RequestHeaderValue(session, "authorization");
      if (!TokenAccepted(auth ? auth : "", self->options_.token)) {
        self->Log(std::string("401 to ") + peer + ": " +
                  (auth ? "wrong token" : "no Authorization header"));
        refuse(401, "a token is required (HTTP Basic password or Bearer)");
        return;
      }
    }
    if (info->method != m_post) return;  // xmlrpc-c answers 405
    const char* te = RequestHeaderValue(session, "transfer-encoding");
    if (te) return refuse(411, "Transfer-Encoding is not accepted: send Content-Length");
    const char* cl = RequestHeaderValue(session, "content-length");
    if (!cl) return refuse(411, "Content-Length is required");
    const std::string length(cl);
    if (length.empty() || length.find_first_not_of("0123456789") != std::string::npos)
      return refuse(400, "Content-Length must be a decimal number");
    // More than 12 digits is above any cap (1 GiB at most): no need to convert it.
    const double bytes = length.size() > 12 ? 1e13 : std::stod(length);
    if (bytes > static_cast<double>(self->options_.max_request_bytes)) {
      self->Log("413 to " + peer + ": Content-Length " + length + " above the cap of " +
                std::to_string(self->options_.max_request_bytes));
      return refuse(413, "the request is larger than the server's cap of " +
                             std::to_string(self->options_.max_request_bytes) + " bytes");
    }
    self->SetDeadline(self->options_.header_timeout_s + bytes / self->options_.min_body_rate,
                      "body");
  }

  // xmlrpc-c call processor: the whole body has arrived.
  static void Process(xmlrpc_env* env, void* self_ptr, const char* xml, size_t len, TSession*,
                      xmlrpc_mem_block** response) {
    Transport* self = static_cast<Transport*>(self_ptr);
    self->SetDeadline(-1, "processing");
    const std::string out = self->service_->HandleXml(std::string(xml, len));
    *response = XMLRPC_MEMBLOCK_NEW(char, env, 0);
    if (!env->fault_occurred) XMLRPC_MEMBLOCK_APPEND(char, env, *response, out.data(), out.size());
    self->SetDeadline(self->options_.header_timeout_s +
                          static_cast<double>(out.size()) / self->options_.min_body_rate,
                      "response");
  }

  void Serve(int listen_fd, const std::function<void(int)>& on_listening, int port) {
    xmlrpc_env env;
    xmlrpc_env_init(&env);
    static std::once_flag abyss_once;
    std::call_once(abyss_once, [&]() { xmlrpc_server_abyss_global_init(&env); });
    Require(!env.fault_occurred, "", "server",
            std::string("Abyss init failed: ") + (env.fault_string ? env.fault_string : ""));
    TServer abyss;
    Require(ServerCreateNoAccept(&abyss, "dlppf", nullptr, nullptr), "", "server",
            "Abyss ServerCreateNoAccept failed");
    // Abyss's own read timeout counts whole seconds from time(): a 1 s timeout can expire at once
    // when the second turns (fuzz_transport met a 408 for a complete request that way). The
    // watchdog keeps the real deadlines; Abyss only ever reads headers that have all arrived, so
    // its timeout is given 2 s of slack.
    ServerSetTimeout(&abyss, static_cast<uint32_t>(std::ceil(options_.header_timeout_s)) + 2);
    ServerSetKeepaliveTimeout(&abyss, 1);
    ServerSetKeepaliveMaxConn(&abyss, 1);
    ServerSetAdvertise(&abyss, false);
    xmlrpc_server_abyss_handler_parms parms{};
    parms.xml_processor = &Transport::Process;
    parms.xml_processor_arg = this;
    parms.xml_processor_max_stack = 1 << 20;
    parms.uri_path = "/RPC2";
    parms.chunk_response = false;
    parms.allow_origin = nullptr;
    // The whole struct (XMLRPC_AHPSIZE computes member offsets through a null pointer: undefined).
    xmlrpc_server_abyss_set_handler3(&env, &abyss, &parms, static_cast<unsigned>(sizeof(parms)));
    abyss_bool added = false;
    if (!env.fault_occurred) {
      ServerReqHandler3 gate{};
      gate.handleReq = &Transport::Gate;
      gate.userdata = this;
      ServerAddHandler3(&abyss, &gate, &added);
    }
    if (env.fault_occurred || !added) {
      const std::string why = env.fault_occurred ? env.fault_string : "ServerAddHandler3 failed";
      xmlrpc_env_clean(&env);
      ServerFree(&abyss);
      ThrowError("", "server", "cannot set up the Abyss handlers: " + why);
    }
    xmlrpc_env_clean(&env);
    abyss_ = &abyss;

    std::thread watchdog([this]() { Watch(); });
    if (on_listening) on_listening(port);
    AcceptLoop(listen_fd);
    // Stopping: running calls finish (up to 5 s), then every connection left is cut.
    {
      std::unique_lock<std::mutex> l(mutex_);
      stopping_ = true;
      cv_.wait_for(l, std::chrono::seconds(5), [&]() { return conns_.empty(); });
      for (auto& [id, c] : conns_) {
        shutdown(c->fd, SHUT_RDWR);
        c->cut = true;
      }
      cv_.wait(l, [&]() { return conns_.empty(); });
      watchdog_stop_ = true;
      workers_stop_ = true;
    }
    cv_.notify_all();
    jobs_cv_.notify_all();
    for (std::thread& w : workers_) w.join();
    watchdog.join();
    ServerFree(&abyss);
  }

  void Stop() {
    {
      std::lock_guard<std::mutex> l(mutex_);
      stop_requested_ = true;
    }
    Wake();
  }

  bool MakeWakePipe() { return pipe2(wake_, O_NONBLOCK | O_CLOEXEC) == 0; }
  void CloseWakePipe() {
    for (int& fd : wake_) {
      if (fd >= 0) close(fd);
      fd = -1;
    }
  }

 private:
  // Wakes the accept loop (a stop, or a slot freed for a parked connection). The pipe is
  // non-blocking: when it is full a wake-up is pending anyway.
  void Wake() {
    const char b = 1;
    if (wake_[1] >= 0 && write(wake_[1], &b, 1) < 0) {
      // EAGAIN: a wake-up is already pending.
    }
  }

  // A connection accepted while its address (or the server) had no free slot: parked, unread, for
  // up to kParkSeconds. A client that just finished a request and reconnects at once finds the slot
  // its last connection is still giving back; a flood gets 503 once its wait is over.
  struct Parked {
    std::shared_ptr<Conn> conn;
    Clock::time_point since;
  };
  static constexpr double kParkSeconds = 1.0;
  static constexpr size_t kMaxParked = 256;

  // "" when `c` can start now; else why not. Under mutex_.
  std::string NoSlot(const Conn& c) {
    if (static_cast<int>(conns_.size()) >= options_.threads)
      return "all " + std::to_string(options_.threads) + " connection slots are in use";
    const auto it = per_address_.find(c.address);
    if (it != per_address_.end() && it->second >= options_.max_conn_per_address)
      return c.peer.substr(0, c.peer.find(':')) + " already has " +
             std::to_string(options_.max_conn_per_address) + " connections";
    return "";
  }

  void Start(const std::shared_ptr<Conn>& c) {  // under mutex_
    conns_[next_id_] = c;
    ++per_address_[c->address];
    if (counters_) ++counters_->connections;
    jobs_.emplace_back(c, next_id_);
    ++next_id_;
    // A pool of at most `threads` workers, kept for the server's life: libraries keep per-thread state
    // that outlives a thread (Embree's build allocator registers one block per thread that commits a
    // scene and frees it only at exit), so a thread per connection grew RSS by ~1.5 KB per capture.
    if (idle_workers_ < static_cast<int>(jobs_.size()) && static_cast<int>(workers_.size()) < options_.threads)
      workers_.emplace_back([this]() { Work(); });
    else
      jobs_cv_.notify_one();
  }

  // A pool worker: serves accepted connections one at a time until the server stops.
  void Work() {
    std::unique_lock<std::mutex> l(mutex_);
    while (true) {
      ++idle_workers_;
      jobs_cv_.wait(l, [&]() { return workers_stop_ || !jobs_.empty(); });
      --idle_workers_;
      if (jobs_.empty()) return;  // stopping, nothing left to serve
      const auto [c, id] = jobs_.front();
      jobs_.pop_front();
      l.unlock();
      RunConnection(c, id);
      l.lock();
    }
  }

  // 503 without reading the request; MSG_NOSIGNAL and MSG_DONTWAIT: a client that is gone or does
  // not read costs nothing.
  void Refuse(const Conn& c, const std::string& why) {
    const std::string body = "server busy: " + why + "\n";
    const std::string msg =
        "HTTP/1.1 503 Service Unavailable\r\nConnection: close\r\nRetry-After: 1\r\n"
        "Content-Type: text/plain\r\nContent-Length: " +
        std::to_string(body.size()) + "\r\n\r\n" + body;
    if (send(c.fd, msg.data(), msg.size(), MSG_NOSIGNAL | MSG_DONTWAIT) < 0) {
      // The client is gone: nothing to tell it.
    }
    close(c.fd);
    if (refusals_++ % 100 == 0)
      Log("503 to " + c.peer + ": " + why + " (" + std::to_string(refusals_) + " refused so far)");
  }

  // Starts the parked connections that now have a slot, in arrival order, and refuses those whose
  // wait is over. Under mutex_; returns the refusals to send outside it.
  std::vector<std::pair<std::shared_ptr<Conn>, std::string>> ServeParked(Clock::time_point now) {
    std::vector<std::pair<std::shared_ptr<Conn>, std::string>> refused;
    for (auto it = parked_.begin(); it != parked_.end();) {
      const std::string why = NoSlot(*it->conn);
      if (why.empty()) {
        Start(it->conn);
        it = parked_.erase(it);
      } else if (std::chrono::duration<double>(now - it->since).count() >= kParkSeconds) {
        refused.emplace_back(it->conn, why);
        it = parked_.erase(it);
      } else {
        ++it;
      }
    }
    return refused;
  }

  void AcceptLoop(int listen_fd) {
    while (true) {
      pollfd fds[2] = {{listen_fd, POLLIN, 0}, {wake_[0], POLLIN, 0}};
      int wait_ms = 1000;
      {
        std::lock_guard<std::mutex> l(mutex_);
        if (!parked_.empty()) wait_ms = 20;
      }
      const int r = poll(fds, 2, wait_ms);
      if (r < 0 && errno != EINTR) {
        Log(std::string("poll failed: ") + std::strerror(errno));
        return;
      }
      if (r > 0 && (fds[1].revents & POLLIN)) {
        char buf[64];
        while (read(wake_[0], buf, sizeof(buf)) > 0) {
        }
      }
      std::vector<std::pair<std::shared_ptr<Conn>, std::string>> refused;
      {
        std::lock_guard<std::mutex> l(mutex_);
        if (stop_requested_) {
          for (Parked& p : parked_) close(p.conn->fd);
          parked_.clear();
          return;
        }
        refused = ServeParked(Clock::now());
      }
      for (const auto& [c, why] : refused) Refuse(*c, why);
      if (r <= 0 || !(fds[0].revents & POLLIN)) continue;
      sockaddr_in peer{};
      socklen_t len = sizeof(peer);
      const int fd = accept4(listen_fd, reinterpret_cast<sockaddr*>(&peer), &len, SOCK_CLOEXEC);
      if (fd < 0) {
        if (errno == EMFILE || errno == ENFILE) {
          Log("accept: out of file descriptors");
          std::this_thread::sleep_for(std::chrono::milliseconds(100));
        }
        continue;
      }
      char text[INET_ADDRSTRLEN] = "?";
      inet_ntop(AF_INET, &peer.sin_addr, text, sizeof(text));
      auto c = std::make_shared<Conn>();
      c->fd = fd;
      c->address = ntohl(peer.sin_addr.s_addr);
      c->peer = std::string(text) + ":" + std::to_string(ntohs(peer.sin_port));
      const Clock::time_point now = Clock::now();
      c->deadline = now + std::chrono::duration_cast<Clock::duration>(
                              std::chrono::duration<double>(options_.header_timeout_s));
      std::string why;
      {
        std::lock_guard<std::mutex> l(mutex_);
        why = NoSlot(*c);
        if (why.empty()) {
          Start(c);
        } else if (parked_.size() < kMaxParked) {
          parked_.push_back({c, now});
          why.clear();
        } else {
          why += "; " + std::to_string(kMaxParked) + " more are waiting";
        }
      }
      if (!why.empty()) Refuse(*c, why);
    }
  }

  // Waits, without reading, until the socket holds the whole header block (up to a blank line) or
  // the header deadline passes. Abyss only ever sees complete headers: its RequestRead leaks the
  // fields it has parsed when a client hangs up or stalls mid-header (found by fuzz_transport), and
  // a stalled header costs no Abyss state. SO_RCVLOWAT makes poll wait for more bytes than are
  // already there, so a trickling client costs one wake-up per byte, not a spin. Headers beyond
  // kMaxHeaderBytes get 431: Abyss reads the request line and headers into its 4096-byte connection
  // buffer and fails (and leaks, as above) on a longer header block.
  static constexpr int kMaxHeaderBytes = 4000;

  // RFC 9112's request syntax, checked before Abyss parses it, in the subset Abyss parses without
  // failing. Abyss's RequestRead copies the request line, path and host and frees them only for a
  // request it accepted (RequestFree checks validRequest), so every request it refuses after the
  // request line leaks them (fuzz_transport found it). Refused here, with 400, are: a request line
  // other than "METHOD SP /target SP HTTP/1.x" (a bad %-escape included); a header line that is not
  // "token:" followed by the end of the line, a space or a tab (Abyss reads the name up to the first
  // white space, so "Name:value" fails there); control characters, obsolete line folding; a Host
  // whose port is not 1-65534; Range and the non-standard Cookies header (Abyss's list parser), none
  // of which an XML-RPC POST needs. Lines end with CRLF or LF.
  static bool HeaderSyntaxOk(std::string_view head) {
    auto is_tchar = [](unsigned char ch) { return std::isalnum(ch) || std::strchr("!#$%&'*+-.^_`|~", ch) != nullptr; };
    auto is_hex = [](char ch) { return std::isxdigit(static_cast<unsigned char>(ch)) != 0; };
    size_t pos = 0;
    bool first = true;
    while (pos <= head.size()) {
      size_t nl = head.find('\n', pos);
      if (nl == std::string_view::npos) nl = head.size();
      std::string_view line = head.substr(pos, nl - pos);
      if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
      for (const char ch : line) {
        const unsigned char u = static_cast<unsigned char>(ch);
        if ((u < 0x20 && u != '\t') || u == 0x7f) return false;  // no control characters, no bare CR
      }
      if (first) {
        const size_t sp1 = line.find(' ');
        const size_t sp2 = sp1 == std::string_view::npos ? sp1 : line.find(' ', sp1 + 1);
        if (sp1 == 0 || sp2 == std::string_view::npos || sp2 == sp1 + 1) return false;
        for (size_t i = 0; i < sp1; ++i)
          if (!is_tchar(static_cast<unsigned char>(line[i]))) return false;
        const std::string_view target = line.substr(sp1 + 1, sp2 - sp1 - 1);
        if (target[0] != '/' || target.find_first_of("\t*") != std::string_view::npos) return false;
        for (size_t i = 0; i < target.size(); ++i)
          if (target[i] == '%' && (i + 2 >= target.size() || !is_hex(target[i + 1]) || !is_hex(target[i + 2]))) return false;
        const std::string_view version = line.substr(sp2 + 1);
        if (version != "HTTP/1.1" && version != "HTTP/1.0") return false;
        first = false;
      } else {
        const size_t colon = line.find(':');
        if (colon == 0 || colon == std::string_view::npos) return false;  // also refuses obs-fold
        std::string name;
        for (size_t i = 0; i < colon; ++i) {
          const unsigned char u = static_cast<unsigned char>(line[i]);
          if (!is_tchar(u)) return false;
          name += static_cast<char>(std::tolower(u));
        }
        if (colon + 1 < line.size() && line[colon + 1] != ' ' && line[colon + 1] != '\t') return false;
        if (name == "range" || name == "cookies") return false;
        if (name == "host") {
          std::string_view value = line.substr(colon + 1);
          const size_t b = value.find_first_not_of(" \t"), e = value.find_last_not_of(" \t");
          value = b == std::string_view::npos ? std::string_view() : value.substr(b, e - b + 1);
          const size_t port_at = value.find(':');
          if (port_at != std::string_view::npos) {
            const std::string_view port = value.substr(port_at + 1);
            if (port.empty() || port.size() > 5 || port.find_first_not_of("0123456789") != std::string_view::npos) return false;
            const int p = std::stoi(std::string(port));
            if (p < 1 || p > 65534) return false;
          }
        }
      }
      if (nl == head.size()) break;
      pos = nl + 1;
    }
    return !first;
  }

  bool WaitForHeaders(const Conn& c) {
    std::vector<char> buf(kMaxHeaderBytes);
    Clock::time_point deadline;
    {
      std::lock_guard<std::mutex> l(mutex_);
      deadline = c.deadline;
    }
    int have = 0;
    auto answer = [&](const char* status) {
      const std::string msg =
          std::string("HTTP/1.1 ") + status + "\r\nConnection: close\r\nContent-Length: 0\r\n\r\n";
      if (send(c.fd, msg.data(), msg.size(), MSG_NOSIGNAL | MSG_DONTWAIT) < 0) {
        // Gone: nothing to tell.
      }
      Drain(c.fd);  // the rest of the request is unread: a close now would reset the answer away
      return false;
    };
    while (true) {
      const int left = static_cast<int>(
          std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count());
      if (left <= 0) return answer("408 Request Timeout");
      const int lowat = have + 1;
      setsockopt(c.fd, SOL_SOCKET, SO_RCVLOWAT, &lowat, sizeof(lowat));
      pollfd p{c.fd, POLLIN, 0};
      const int r = poll(&p, 1, left);
      if (r < 0 && errno == EINTR) continue;
      if (r == 0) return answer("408 Request Timeout");
      if (r < 0) return false;
      const ssize_t n = recv(c.fd, buf.data(), buf.size(), MSG_PEEK | MSG_DONTWAIT);
      // The client hung up (or reset) before its headers ended. A hang-up after some bytes leaves
      // them readable and poll returns at once: no growth means no more will come (without this
      // check the loop spun until the deadline, found by fuzz_transport as a starved status call).
      if (n <= 0 || n <= have) return false;
      const std::string_view got(buf.data(), static_cast<size_t>(n));
      size_t end = got.find("\r\n\r\n");
      if (end == std::string_view::npos) end = got.find("\n\n");
      if (end != std::string_view::npos) {
        if (!HeaderSyntaxOk(got.substr(0, end))) return answer("400 Bad Request");
        break;
      }
      if (n >= kMaxHeaderBytes) return answer("431 Request Header Fields Too Large");
      have = static_cast<int>(n);
    }
    const int one = 1;
    setsockopt(c.fd, SOL_SOCKET, SO_RCVLOWAT, &one, sizeof(one));
    return true;
  }

  void RunConnection(std::shared_ptr<Conn> c, uint64_t id) {
    current_conn = c.get();
    TChannel* channel = nullptr;
    abyss_unix_chaninfo* info = nullptr;
    const char* error = nullptr;
    if (!WaitForHeaders(*c)) {
      Finish(c, id);
      return;
    }
    // A client that reset its connection meanwhile has nothing left to serve; Abyss's
    // ChannelUnixCreateFd also leaks its channel info on that error path (xmlrpc-c 1.33.14, found
    // by fuzz_transport), which this check leaves to a race of microseconds.
    sockaddr_in peer{};
    socklen_t peer_len = sizeof(peer);
    if (getpeername(c->fd, reinterpret_cast<sockaddr*>(&peer), &peer_len) != 0) {
      Finish(c, id);
      return;
    }
    ChannelUnixCreateFd(c->fd, &channel, &info, &error);
    if (error) {
      // The client hung up before its connection started (Abyss finds no peer): nothing to serve.
      std::free(
          const_cast<char*>(error));  // xmlrpc_asprintf's malloc (xmlrpc_strfree is not exported)
    } else {
      ServerRunChannel(abyss_, channel, info, &error);
      if (error) {
        Log("cannot serve " + c->peer + ": " + error);
        std::free(const_cast<char*>(error));
      }
      ChannelDestroy(channel);
      free(info);
    }
    bool drain;
    {
      std::lock_guard<std::mutex> l(mutex_);
      drain = c->refused && !c->cut;
    }
    if (drain) Drain(c->fd);
    Finish(c, id);
  }

  void Finish(const std::shared_ptr<Conn>& c, uint64_t id) {
    {
      std::lock_guard<std::mutex> l(mutex_);
      current_conn = nullptr;
      if (c->cut) Log("cut " + c->peer + ": " + c->phase + " not done within its deadline");
      // Closed under the lock: the watchdog never shuts down a descriptor that was reused.
      close(c->fd);
      conns_.erase(id);
      if (--per_address_[c->address] == 0) per_address_.erase(c->address);
      if (counters_) --counters_->connections;
      // Under the lock: once Serve sees no connection left it stops the workers and returns.
      Wake();  // a parked connection may take the slot
      cv_.notify_all();
    }
  }

  // After a refusal the client may still be sending its body: closing now would reset the
  // connection and could destroy the answer before the client reads it. Read and drop what comes,
  // for at most 0.5 s and 1 MiB, as servers' "lingering close" does.
  static void Drain(int fd) {
    shutdown(fd, SHUT_WR);
    const Clock::time_point end = Clock::now() + std::chrono::milliseconds(500);
    char buf[16384];
    size_t total = 0;
    while (total < (1u << 20)) {
      const int left = static_cast<int>(
          std::chrono::duration_cast<std::chrono::milliseconds>(end - Clock::now()).count());
      if (left <= 0) break;
      pollfd p{fd, POLLIN, 0};
      if (poll(&p, 1, left) <= 0) break;
      const ssize_t n = recv(fd, buf, sizeof(buf), MSG_DONTWAIT);
      if (n <= 0) break;
      total += static_cast<size_t>(n);
    }
  }

  void Watch() {
    std::unique_lock<std::mutex> l(mutex_);
    while (!watchdog_stop_) {
      cv_.wait_for(l, std::chrono::milliseconds(100));
      const Clock::time_point now = Clock::now();
      for (auto& [id, c] : conns_) {
        if (!c->cut && c->deadline < now) {
          c->cut = true;
          shutdown(c->fd,
                   SHUT_RDWR);  // Abyss's read or write fails; its thread ends the connection
        }
      }
    }
  }

  XmlRpcService* service_;
  ServerOptions options_;
  ServerCounters* counters_;
  TServer* abyss_ = nullptr;
  int wake_[2] = {-1, -1};
  std::mutex log_mutex_;
  std::mutex mutex_;  // guards everything below and every Conn's fields
  std::condition_variable cv_;
  std::map<uint64_t, std::shared_ptr<Conn>> conns_;
  std::map<uint32_t, int> per_address_;
  std::deque<Parked> parked_;  // accept loop only
  uint64_t refusals_ = 0;      // accept loop only
  uint64_t next_id_ = 0;
  std::condition_variable jobs_cv_;
  std::deque<std::pair<std::shared_ptr<Conn>, uint64_t>> jobs_;  // accepted, waiting for a worker
  std::vector<std::thread> workers_;
  int idle_workers_ = 0;
  bool workers_stop_ = false;
  bool stop_requested_ = false;
  bool stopping_ = false;
  bool watchdog_stop_ = false;
};

}  // namespace

void ServeXmlRpc(XmlRpcService* service, const ServerOptions& options,
                 const std::function<void(int port)>& on_listening, ServerCounters* counters) {
  if (const std::string e = options.Check(); !e.empty()) ThrowError("", "server options", e);
  // A client that hangs up before its answer makes send() fail with EPIPE instead of killing the
  // process.
  signal(SIGPIPE, SIG_IGN);
  // The parser's own cap, behind the transport's Content-Length check (HandleXml callers too).
  xmlrpc_limit_set(XMLRPC_XML_SIZE_LIMIT_ID, std::max(options.max_request_bytes, options.parser_limit_bytes));
  const int fd = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  Require(fd >= 0, "", "server", std::string("cannot create a socket: ") + std::strerror(errno));
  const int one = 1;
  setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one));
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<uint16_t>(options.port));
  inet_pton(AF_INET, options.bind.c_str(), &addr.sin_addr);
  if (::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0 || listen(fd, 128) != 0) {
    const std::string why = std::strerror(errno);
    close(fd);
    ThrowError(
        "", "server",
        "cannot listen on " + options.bind + ":" + std::to_string(options.port) + ": " + why);
  }
  socklen_t len = sizeof(addr);
  getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len);
  const int port = ntohs(addr.sin_port);

  Transport transport(service, options, counters);
  if (!transport.MakeWakePipe()) {
    close(fd);
    ThrowError("", "server", std::string("cannot create a pipe: ") + std::strerror(errno));
  }
  // SIGTERM and SIGINT go to a waiter thread (blocked everywhere else, the server's threads
  // included).
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGUSR1);  // the waiter's own stop signal
  sigset_t previous;
  pthread_sigmask(SIG_BLOCK, &signals, &previous);
  std::thread waiter([&]() {
    int sig = 0;
    sigwait(&signals, &sig);
    if (sig != SIGUSR1) {
      service->Stop();
      transport.Stop();
    }
  });
  service->set_shutdown_callback([&]() { transport.Stop(); });
  auto finish = [&]() {
    pthread_kill(waiter.native_handle(), SIGUSR1);
    waiter.join();
    service->set_shutdown_callback({});
    pthread_sigmask(SIG_SETMASK, &previous, nullptr);
    transport.CloseWakePipe();
    close(fd);
  };
  try {
    transport.Serve(fd, on_listening, port);
  } catch (...) {
    finish();
    throw;
  }
  finish();
}

}  // namespace dlppf
