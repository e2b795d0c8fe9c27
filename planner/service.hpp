#pragma once
/// \file The planning service (`teamgrasp serve`): keeps caches open in
/// Planners and answers plan requests from many clients at once over a Unix
/// socket, one JSON object per line (formats/README.md, "Service protocol").
/// Requests on one connection run side by side and may be cancelled by id;
/// a malformed or hostile request gets an error reply and the connection
/// goes on.
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace teamgrasp {

struct ServiceOptions {
  std::string socket;                ///< path of the Unix socket
  std::vector<std::string> caches;   ///< cache files; requests name one by its path as given, its file name or its index
  double max_time_limit = 60;        ///< s: a request's time limit is capped here
  int max_in_flight = 16;            ///< plan requests per connection running at once
  std::function<void(const std::string&)> log;  ///< one line per event (may be empty)
};

class Service {
 public:
  /// Opens every cache (teamgrasp::Error when one cannot be used) and binds
  /// the socket: an existing socket file that nothing listens on is
  /// replaced; any other existing file, or a socket a server answers on, is
  /// refused (std::runtime_error naming it).
  explicit Service(ServiceOptions options);
  ~Service();
  Service(const Service&) = delete;
  Service& operator=(const Service&) = delete;

  /// Serves until stop() (or, with handle_signals, SIGTERM or SIGINT):
  /// then stops accepting, cancels the running requests, closes every
  /// connection, removes the socket file and returns.
  void run(bool handle_signals = false);
  /// Thread-safe and async-signal-safe.
  void stop();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace teamgrasp
