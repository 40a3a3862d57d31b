// The HTTP transport of the service: xmlrpc-c's Abyss server on a socket dlppf binds itself (so that the
// address is loopback unless told otherwise, and port 0 picks a free port), stopped by the `shutdown`
// method or by SIGTERM / SIGINT.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <pthread.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>

#include <xmlrpc-c/base.h>
#include <xmlrpc-c/registry.hpp>
#include <xmlrpc-c/server_abyss.hpp>

#include <cerrno>
#include <cstring>
#include <thread>

#include "src/core/error.h"
#include "src/server/service.h"

namespace dlppf {

std::string ServerOptions::Check() const {
  in_addr a;
  if (inet_pton(AF_INET, bind.c_str(), &a) != 1) return "bind must be an IPv4 address (e.g. 127.0.0.1), got '" + bind + "'";
  if (port < 0 || port > 65535) return "port must be in [0, 65535]";
  if (max_request_bytes < 1024 || max_request_bytes > (size_t{1} << 30)) return "max_request_bytes must be in [1 KiB, 1 GiB]";
  if (threads < 1 || threads > 256) return "threads must be in [1, 256]";
  return "";
}

void ServeXmlRpc(PipelineService* service, const ServerOptions& options, const std::function<void(int port)>& on_listening) {
  if (const std::string e = options.Check(); !e.empty()) ThrowError("", "server options", e);
  // Requests above the cap are refused by the XML parser with a fault (XML-RPC's "limit exceeded").
  xmlrpc_limit_set(XMLRPC_XML_SIZE_LIMIT_ID, options.max_request_bytes);
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  Require(fd >= 0, "", "server", std::string("cannot create a socket: ") + std::strerror(errno));
  const int one = 1;
  setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one));
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<uint16_t>(options.port));
  inet_pton(AF_INET, options.bind.c_str(), &addr.sin_addr);
  if (::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0 || listen(fd, 64) != 0) {
    const std::string why = std::strerror(errno);
    close(fd);
    ThrowError("", "server", "cannot listen on " + options.bind + ":" + std::to_string(options.port) + ": " + why);
  }
  socklen_t len = sizeof(addr);
  getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len);
  const int port = ntohs(addr.sin_port);

  // SIGTERM and SIGINT go to a waiter thread (blocked everywhere else, the server's threads included).
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGUSR1);  // the waiter's own stop signal
  sigset_t previous;
  pthread_sigmask(SIG_BLOCK, &signals, &previous);

  const xmlrpc_c::registry* registry = static_cast<const xmlrpc_c::registry*>(service->registry());
  xmlrpc_c::serverAbyss server(xmlrpc_c::serverAbyss::constrOpt()
                                   .registryP(registry)
                                   .socketFd(fd)
                                   .maxConn(static_cast<unsigned>(options.threads))
                                   // An idle keep-alive connection frees its slot after 2 s: a
                                   // client that went quiet does not starve new ones for long.
                                   .keepaliveTimeout(2)
                                   .timeout(30)
                                   .serverOwnsSignals(false)
                                   .dontAdvertise(true));
  std::thread waiter([&]() {
    int sig = 0;
    sigwait(&signals, &sig);
    if (sig != SIGUSR1) server.terminate();
  });
  service->set_shutdown_callback([&]() { server.terminate(); });
  if (on_listening) on_listening(port);
  try {
    server.run();
  } catch (...) {
    pthread_kill(waiter.native_handle(), SIGUSR1);
    waiter.join();
    service->set_shutdown_callback({});
    pthread_sigmask(SIG_SETMASK, &previous, nullptr);
    close(fd);
    throw;
  }
  pthread_kill(waiter.native_handle(), SIGUSR1);
  waiter.join();
  service->set_shutdown_callback({});
  pthread_sigmask(SIG_SETMASK, &previous, nullptr);
  close(fd);
}

}  // namespace dlppf
