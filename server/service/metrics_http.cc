// The metrics endpoint (cpp-httplib's server; its header stays in this file).
#include "server/service/metrics_http.h"

#include <arpa/inet.h>
#include <httplib.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <thread>
#include <utility>

namespace trajlib::service {

struct MetricsHttpServer::Impl {
  httplib::Server http;
  std::thread thread;
  uint16_t port = 0;
};

namespace {

constexpr const char* kHost = "127.0.0.1";

/// Whether 127.0.0.1:port can be bound, as httplib binds it (SO_REUSEADDR); the system's
/// reason when not. httplib reports only that binding failed.
Status CheckBindable(uint16_t port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return Status::Unavailable(std::string("socket: ") + std::strerror(errno));
  const int yes = 1;
  (void)::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(port);
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  const int rc = ::bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr);
  const int err = errno;
  ::close(fd);
  if (rc != 0) {
    return Status::Unavailable(std::string("--metrics-port: cannot listen on ") + kHost + ":" +
                               std::to_string(port) + ": " + std::strerror(err));
  }
  return Status::Ok();
}

}  // namespace

MetricsHttpServer::MetricsHttpServer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

StatusOr<std::unique_ptr<MetricsHttpServer>> MetricsHttpServer::Bind(uint16_t port) {
  if (port == 0) return Status::InvalidArgument("--metrics-port: 0 is no port (off)");
  TRAJLIB_RETURN_IF_ERROR(CheckBindable(port));
  auto impl = std::make_unique<Impl>();
  impl->port = port;
  impl->http.set_address_family(AF_INET);
  if (!impl->http.bind_to_port(kHost, port)) {
    return Status::Unavailable(std::string("--metrics-port: cannot listen on ") + kHost + ":" +
                               std::to_string(port));
  }
  return std::unique_ptr<MetricsHttpServer>(new MetricsHttpServer(std::move(impl)));
}

void MetricsHttpServer::Serve(std::function<std::string()> text) {
  impl_->http.Get("/metrics",
                  [text = std::move(text)](const httplib::Request&, httplib::Response& res) {
                    res.set_content(text(), "text/plain; version=0.0.4; charset=utf-8");
                  });
  impl_->thread = std::thread([impl = impl_.get()] { (void)impl->http.listen_after_bind(); });
  // Running before Serve returns, so that a stop right after it is not missed (httplib's stop
  // does nothing to a server that is not running yet).
  while (!impl_->http.is_running()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
}

uint16_t MetricsHttpServer::port() const { return impl_->port; }

MetricsHttpServer::~MetricsHttpServer() {
  impl_->http.stop();
  if (impl_->thread.joinable()) impl_->thread.join();
}

}  // namespace trajlib::service
