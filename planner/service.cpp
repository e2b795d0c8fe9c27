#include "planner/service.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <optional>
#include <cerrno>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <filesystem>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <stop_token>
#include <thread>

#include "formats/detail/json_reader.hpp"
#include "formats/error.hpp"
#include "formats/plan.hpp"
#include "teamgrasp/planner.hpp"

namespace teamgrasp {

namespace {

using nlohmann::json;

constexpr std::size_t kMaxLine = 1 << 20;  // bytes of one request line

int g_signal_pipe = -1;  // the running service's wake-up pipe (signals)

void on_signal(int) {
  if (g_signal_pipe >= 0) {
    const char c = 's';
    [[maybe_unused]] auto n = ::write(g_signal_pipe, &c, 1);
  }
}

std::string sys_error(const std::string& what) { return what + ": " + std::strerror(errno); }

}  // namespace

struct Service::Impl {
  ServiceOptions opt;
  std::vector<std::unique_ptr<Planner>> planners;
  int listen_fd = -1;
  int wake[2] = {-1, -1};
  std::atomic<bool> stopping{false};

  struct Connection {
    int fd = -1;
    std::mutex write_mu, mu;
    std::map<std::string, std::shared_ptr<std::stop_source>> inflight;  // by id (JSON text)
    int running = 0;
    ~Connection() {
      if (fd >= 0) ::close(fd);
    }
  };
  struct Task {
    std::shared_ptr<Connection> conn;
    json id;
    std::string key;
    int cache = 0;
    Request request;
    bool full = true;
    std::shared_ptr<std::stop_source> stop;
  };
  std::mutex qmu;
  std::condition_variable qcv;
  std::deque<Task> queue;
  std::vector<std::thread> workers;
  std::mutex cmu;
  std::condition_variable ccv;
  int readers = 0;
  std::vector<std::weak_ptr<Connection>> connections;

  void log(const std::string& s) const {
    if (opt.log) opt.log(s);
  }

  // ---- requests ----

  static json error_reply(const json& id, const std::string& why) { return {{"id", id}, {"ok", false}, {"error", why}}; }

  int find_cache(const json& j) const {
    if (j.is_number_integer()) {
      const auto k = j.get<std::int64_t>();
      if (k < 0 || k >= static_cast<std::int64_t>(planners.size())) throw std::invalid_argument("\"cache\": no cache number " + j.dump());
      return static_cast<int>(k);
    }
    if (!j.is_string()) throw std::invalid_argument("\"cache\" must be a cache's path, file name or index");
    const std::string name = j.get<std::string>();
    for (std::size_t k = 0; k < planners.size(); ++k)
      if (opt.caches[k] == name || std::filesystem::path(opt.caches[k]).filename() == name) return static_cast<int>(k);
    throw std::invalid_argument("\"cache\": no cache \"" + name + "\" is served");
  }

  // Parses a plan request into a task; throws std::invalid_argument or InputError.
  Task parse_plan(const json& j) const {
    Task t;
    t.id = j.contains("id") ? j["id"] : json(nullptr);
    for (const auto& [k, _] : j.items())
      if (k != "id" && k != "op" && k != "cache" && k != "algorithm" && k != "time_limit" && k != "seed" && k != "threads" &&
          k != "changes" && k != "reply")
        throw std::invalid_argument("unknown key \"" + k + "\"");
    if (j.contains("cache")) t.cache = find_cache(j["cache"]);
    else if (planners.size() != 1) throw std::invalid_argument("\"cache\" is needed: this service has " + std::to_string(planners.size()) + " caches");
    if (j.contains("algorithm")) {
      const auto a = j["algorithm"].is_string() ? parse_algorithm(j["algorithm"].get<std::string>()) : std::nullopt;
      if (!a) throw std::invalid_argument("\"algorithm\" must be anytime, exact, naive, portfolio or all-regrasps");
      t.request.algorithm = *a;
    }
    t.request.time_limit = std::min(1.0, opt.max_time_limit);
    if (j.contains("time_limit")) {
      if (!j["time_limit"].is_number() || !(j["time_limit"].get<double>() > 0))
        throw std::invalid_argument("\"time_limit\" must be a positive number of seconds");
      t.request.time_limit = std::min(j["time_limit"].get<double>(), opt.max_time_limit);
    }
    if (j.contains("seed")) {
      if (!j["seed"].is_number_unsigned()) throw std::invalid_argument("\"seed\" must be an integer >= 0");
      t.request.seed = j["seed"].get<std::uint64_t>();
    }
    t.request.threads = 1;
    if (j.contains("threads")) {
      if (!j["threads"].is_number_integer() || j["threads"].get<std::int64_t>() < 1 || j["threads"].get<std::int64_t>() > 2)
        throw std::invalid_argument("\"threads\" must be 1 or 2");
      t.request.threads = j["threads"].get<int>();
    }
    if (j.contains("reply")) {
      if (j["reply"] != "plan" && j["reply"] != "summary") throw std::invalid_argument("\"reply\" must be \"plan\" or \"summary\"");
      t.full = j["reply"] == "plan";
    }
    if (j.contains("changes")) {
      const auto c = formats::parse_changes(j["changes"].dump(), "request /changes");
      t.request.changes.unavailable = c.unavailable;
      for (const auto& [v, i] : c.excluded) t.request.changes.excluded.push_back({v, i});
      for (const auto& b : c.obstacles) t.request.changes.obstacles.push_back({b.size, b.pose});
    }
    return t;
  }

  json run_task(Task& t) const {
    if (t.stop) t.request.stop = t.stop->get_token();
    const Result r = planners[static_cast<std::size_t>(t.cache)]->plan(t.request);
    json out{{"id", t.id},
             {"ok", true},
             {"status", to_string(r.status)},
             {"termination", to_string(r.termination)},
             {"regrasps", r.regrasps},
             {"transfers", r.transfers},
             {"seconds", r.total},
             {"changes",
              {{"robots_unavailable", r.changes.robots_unavailable},
               {"excluded", r.changes.excluded},
               {"masked_by_obstacles", r.changes.masked_by_obstacles},
               {"seconds", r.changes.seconds}}}};
    if (!r.reason.empty()) out["reason"] = r.reason;
    if (r.infeasible_operation >= 0) out["infeasible_operation"] = r.infeasible_operation_name;
    if (t.full) out["plan"] = json::parse(r.to_json());
    return out;
  }

  // A line's reply when it is not a plan to queue (info, ping, cancel,
  // errors); for a plan, fills `task` and returns null.
  json dispatch(const std::string& line, Connection* conn, std::optional<Task>& task) {
    json j;
    try {
      j = formats::detail::parse_json_text(line, "request");
    } catch (const formats::InputError& e) {
      return error_reply(nullptr, std::string("malformed request: ") + e.what());
    }
    if (!j.is_object()) return error_reply(nullptr, "a request is a JSON object");
    const json id = j.contains("id") ? j["id"] : json(nullptr);
    if (!id.is_null() && !id.is_string() && !id.is_number_integer()) return error_reply(nullptr, "\"id\" must be a string or an integer");
    const std::string op = j.contains("op") && j["op"].is_string() ? j["op"].get<std::string>() : j.contains("op") ? "?" : "plan";
    try {
      if (op == "ping") return {{"id", id}, {"ok", true}};
      if (op == "info") {
        json caches = json::array();
        for (std::size_t k = 0; k < planners.size(); ++k) {
          json vars = json::array();
          for (const auto& [name, n] : planners[k]->variables()) vars.push_back({{"name", name}, {"values", n}});
          json robots = json::array();
          for (const auto& r : planners[k]->robots()) robots.push_back(r.name);
          caches.push_back({{"path", opt.caches[k]}, {"robots", robots}, {"operations", planners[k]->operations()},
                            {"variables", vars}, {"geometry", planners[k]->has_geometry()}});
        }
        return {{"id", id}, {"ok", true}, {"caches", caches}};
      }
      if (op == "cancel") {
        if (!conn) return error_reply(id, "cancel needs a connection");
        std::lock_guard lock(conn->mu);
        const auto it = conn->inflight.find(id.dump());
        const bool found = it != conn->inflight.end();
        if (found) it->second->request_stop();
        return {{"id", id}, {"ok", true}, {"cancelled", found}};
      }
      if (op != "plan") return error_reply(id, "unknown \"op\" (plan, cancel, info or ping)");
      task = parse_plan(j);
      return nullptr;
    } catch (const formats::InputError& e) {
      return error_reply(id, e.what());
    } catch (const std::invalid_argument& e) {
      return error_reply(id, e.what());
    }
  }

  // ---- connections ----

  static void send_line(Connection& c, const json& reply) {
    const std::string text = reply.dump(-1, ' ', false, json::error_handler_t::replace) + "\n";
    std::lock_guard lock(c.write_mu);
    std::size_t at = 0;
    while (at < text.size()) {
      const ssize_t n = ::send(c.fd, text.data() + at, text.size() - at, MSG_NOSIGNAL);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) return;  // the client went away
      at += static_cast<std::size_t>(n);
    }
  }

  void worker() {
    for (;;) {
      Task t;
      {
        std::unique_lock lock(qmu);
        qcv.wait(lock, [&] { return stopping || !queue.empty(); });
        if (queue.empty()) return;
        t = std::move(queue.front());
        queue.pop_front();
      }
      json reply;
      try {
        reply = run_task(t);
      } catch (const Error& e) {
        reply = error_reply(t.id, e.reason());
      } catch (const std::exception& e) {
        reply = error_reply(t.id, std::string("internal error: ") + e.what());
      }
      send_line(*t.conn, reply);
      std::lock_guard lock(t.conn->mu);
      t.conn->inflight.erase(t.key);
      --t.conn->running;
    }
  }

  void reader(std::shared_ptr<Connection> c) {
    std::string buf, line;
    bool skipping = false;  // inside a line past kMaxLine
    char chunk[65536];
    for (;;) {
      const ssize_t n = ::recv(c->fd, chunk, sizeof chunk, 0);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) break;
      buf.append(chunk, static_cast<std::size_t>(n));
      std::size_t start = 0;
      for (std::size_t nl; (nl = buf.find('\n', start)) != std::string::npos; start = nl + 1) {
        if (skipping) {
          skipping = false;
          continue;
        }
        line.assign(buf, start, nl - start);
        if (!line.empty() && line.back() == '\r') line.pop_back();
        if (line.find_first_not_of(" \t") == std::string::npos) continue;
        handle(c, line);
      }
      buf.erase(0, start);
      if (buf.size() > kMaxLine) {
        if (!skipping) send_line(*c, error_reply(nullptr, "a request line longer than " + std::to_string(kMaxLine) + " bytes"));
        skipping = true;
        buf.clear();
      }
    }
    // The client closed: cancel what it still runs.
    std::lock_guard lock(c->mu);
    for (auto& [_, s] : c->inflight) s->request_stop();
  }

  void handle(const std::shared_ptr<Connection>& c, const std::string& line) {
    std::optional<Task> task;
    json reply = dispatch(line, c.get(), task);
    if (!task) {
      send_line(*c, reply);
      return;
    }
    task->conn = c;
    task->key = task->id.dump();
    task->stop = std::make_shared<std::stop_source>();
    {
      std::lock_guard lock(c->mu);
      if (c->running >= opt.max_in_flight) {
        send_line(*c, error_reply(task->id, "too many requests in flight on this connection (at most " + std::to_string(opt.max_in_flight) + ")"));
        return;
      }
      if (!task->id.is_null() && c->inflight.count(task->key)) {
        send_line(*c, error_reply(task->id, "a request with this id is already running"));
        return;
      }
      ++c->running;
      if (!task->id.is_null()) c->inflight[task->key] = task->stop;
    }
    std::lock_guard lock(qmu);
    queue.push_back(std::move(*task));
    qcv.notify_one();
  }

  void bind_socket() {
    struct sockaddr_un addr {};
    addr.sun_family = AF_UNIX;
    if (opt.socket.empty() || opt.socket.size() >= sizeof addr.sun_path)
      throw std::runtime_error(opt.socket + ": a socket path must be 1 to " + std::to_string(sizeof addr.sun_path - 1) + " bytes");
    std::memcpy(addr.sun_path, opt.socket.c_str(), opt.socket.size() + 1);
    struct stat st;
    if (::lstat(opt.socket.c_str(), &st) == 0) {
      if (!S_ISSOCK(st.st_mode))
        throw std::runtime_error(opt.socket + ": exists and is not a socket (refusing to replace it)");
      const int probe = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
      const bool answered = probe >= 0 && ::connect(probe, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0;
      const int err = errno;
      if (probe >= 0) ::close(probe);
      if (answered) throw std::runtime_error(opt.socket + ": a server is listening on this socket");
      if (err != ECONNREFUSED) throw std::runtime_error(opt.socket + ": an existing socket that cannot be probed: " + std::strerror(err));
      ::unlink(opt.socket.c_str());  // stale: nothing listens
    }
    listen_fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (listen_fd < 0) throw std::runtime_error(sys_error("socket"));
    if (::bind(listen_fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) throw std::runtime_error(sys_error(opt.socket + ": bind"));
    if (::listen(listen_fd, 64) != 0) throw std::runtime_error(sys_error(opt.socket + ": listen"));
  }
};

Service::Service(ServiceOptions options) : impl_(std::make_unique<Impl>()) {
  impl_->opt = std::move(options);
  if (impl_->opt.caches.empty()) throw std::runtime_error("serve: no cache given");
  for (const auto& c : impl_->opt.caches) impl_->planners.push_back(std::make_unique<Planner>(c));
  if (::pipe2(impl_->wake, O_CLOEXEC | O_NONBLOCK) != 0) throw std::runtime_error(sys_error("pipe"));
  if (!impl_->opt.socket.empty()) impl_->bind_socket();
}

Service::~Service() {
  if (impl_->listen_fd >= 0) ::close(impl_->listen_fd);
  for (int fd : impl_->wake)
    if (fd >= 0) ::close(fd);
}

void Service::stop() {
  const char c = 'q';
  [[maybe_unused]] auto n = ::write(impl_->wake[1], &c, 1);
}

void Service::run(bool handle_signals) {
  Impl& I = *impl_;
  struct sigaction old_term {}, old_int {};
  if (handle_signals) {
    g_signal_pipe = I.wake[1];
    struct sigaction sa {};
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    ::sigaction(SIGTERM, &sa, &old_term);
    ::sigaction(SIGINT, &sa, &old_int);
  }
  const unsigned n_workers = std::max(2u, std::min(8u, std::thread::hardware_concurrency()));
  for (unsigned k = 0; k < n_workers; ++k) I.workers.emplace_back([&I] { I.worker(); });
  I.log("serving " + std::to_string(I.planners.size()) + " cache(s) on " + I.opt.socket + " with " + std::to_string(n_workers) + " workers");
  for (;;) {
    pollfd fds[2] = {{I.listen_fd, POLLIN, 0}, {I.wake[0], POLLIN, 0}};
    if (::poll(fds, 2, -1) < 0) {
      if (errno == EINTR) continue;
      break;
    }
    if (fds[1].revents) break;
    if (!(fds[0].revents & POLLIN)) continue;
    const int fd = ::accept4(I.listen_fd, nullptr, nullptr, SOCK_CLOEXEC);
    if (fd < 0) continue;
    auto conn = std::make_shared<Impl::Connection>();
    conn->fd = fd;
    {
      std::lock_guard lock(I.cmu);
      ++I.readers;
      I.connections.erase(std::remove_if(I.connections.begin(), I.connections.end(), [](const auto& w) { return w.expired(); }),
                          I.connections.end());
      I.connections.push_back(conn);
    }
    std::thread([&I, conn]() mutable {
      I.reader(conn);
      conn.reset();
      std::lock_guard lock(I.cmu);
      --I.readers;
      I.ccv.notify_all();
    }).detach();
  }
  // Shutdown: no new connections; wake every reader; cancel the running
  // requests; let the workers finish what they hold.
  I.log("shutting down");
  ::close(I.listen_fd);
  I.listen_fd = -1;
  ::unlink(I.opt.socket.c_str());
  {
    std::lock_guard lock(I.cmu);
    for (auto& w : I.connections)
      if (auto c = w.lock()) {
        ::shutdown(c->fd, SHUT_RDWR);
        std::lock_guard l2(c->mu);
        for (auto& [_, s] : c->inflight) s->request_stop();
      }
  }
  {
    std::unique_lock lock(I.cmu);
    I.ccv.wait(lock, [&] { return I.readers == 0; });
  }
  {
    std::lock_guard lock(I.qmu);
    I.stopping = true;
    for (auto& t : I.queue) t.request.time_limit = 1e-6;
    I.qcv.notify_all();
  }
  for (auto& w : I.workers) w.join();
  I.workers.clear();
  if (handle_signals) {
    ::sigaction(SIGTERM, &old_term, nullptr);
    ::sigaction(SIGINT, &old_int, nullptr);
    g_signal_pipe = -1;
  }
}

}  // namespace teamgrasp
