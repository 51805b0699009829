// The metrics endpoint of trajlib-server --metrics-port: Prometheus text over HTTP on
// localhost.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "idl/status.h"

namespace trajlib::service {

/// An HTTP server on 127.0.0.1:port that answers GET /metrics with what `text` returns
/// (Content-Type text/plain; version=0.0.4) and every other path with 404. It binds localhost
/// only: it has no authentication, and the figures name the store's libraries; a scraper on
/// another host reaches it through its own tunnel or proxy.
///
/// Thread-safety: `text` is called on the HTTP server's threads, concurrently with everything
/// else; Serve and destruction from one thread.
class MetricsHttpServer {
 public:
  /// Binds 127.0.0.1:`port` (1..65535) now, so that a port in use is a startup error:
  /// kUnavailable naming the address and the system's reason ("Address already in use").
  /// Answers nothing until Serve.
  static StatusOr<std::unique_ptr<MetricsHttpServer>> Bind(uint16_t port);
  MetricsHttpServer(const MetricsHttpServer&) = delete;
  MetricsHttpServer& operator=(const MetricsHttpServer&) = delete;
  /// Stops answering; returns when the requests in hand are answered.
  ~MetricsHttpServer();

  /// Starts answering on a thread of its own. Call once.
  void Serve(std::function<std::string()> text);

  uint16_t port() const;

 private:
  struct Impl;
  explicit MetricsHttpServer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace trajlib::service
