// bench_planner --cache C [--requests 1000] [--out DIR]: the online planner
// as a robot's computer uses it (bench/README.md, "planner"): request
// latency percentiles and throughput through teamgrasp::Planner (1, 2 and 4
// threads on one Planner) and through `teamgrasp serve` (1, 2 and 4 clients,
// full plan replies), the cost of each online change (a robot unavailable,
// 10 and 100 values excluded, 1, 10 and 100 obstacle boxes), the latency of a
// cancellation, and the service's resident memory over 10 × --requests requests (10,000 by default).
// DIR/planner.json.
#include <CLI/CLI.hpp>

#include <sys/socket.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <signal.h>
#include <spawn.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <thread>

#include "formats/cache.hpp"
#include "page_cache.hpp"
#include "report.hpp"
#include "teamgrasp/planner.hpp"

extern char** environ;

using namespace teamgrasp;
using Clock = std::chrono::steady_clock;

namespace {

double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

struct Pct {
  double p50 = 0, p99 = 0, min = 0, max = 0;
};
Pct percentiles(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  auto at = [&](double q) { return v[std::min(v.size() - 1, static_cast<std::size_t>(q * (v.size() - 1) + 0.5))]; };
  return {at(0.5), at(0.99), v.front(), v.back()};
}
nlohmann::json to_json(const Pct& p) { return {{"p50_s", p.p50}, {"p99_s", p.p99}, {"min_s", p.min}, {"max_s", p.max}}; }
std::string show(const Pct& p) {
  char b[160];
  std::snprintf(b, sizeof b, "p50 %.3f ms, p99 %.3f ms (min %.3f, max %.3f)", p.p50 * 1e3, p.p99 * 1e3, p.min * 1e3, p.max * 1e3);
  return b;
}

// Boxes dropped where the cache's robots stand (within the bounds of its
// value boxes), 5 to 30 cm on a side, from a fixed seed.
std::vector<Obstacle> boxes_for(const std::string& cache, int n, std::uint64_t seed) {
  const auto r = formats::CacheReader::open(cache);
  const auto vb = r.array<float>(formats::cache::Section::ValueBoxes);
  double lo[3] = {1e9, 1e9, 1e9}, hi[3] = {-1e9, -1e9, -1e9};
  for (std::size_t i = 0; i + 5 < vb.size(); i += 6)
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], double(vb[i + k]));
      hi[k] = std::max(hi[k], double(vb[i + 3 + k]));
    }
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<Obstacle> out;
  for (int b = 0; b < n; ++b) {
    Obstacle o;
    for (int k = 0; k < 3; ++k) {
      o.size[k] = 0.05 + 0.25 * u(rng);
      o.pose[k] = lo[k] + (hi[k] - lo[k]) * u(rng);
    }
    o.pose[5] = (2 * u(rng) - 1) * M_PI;
    out.push_back(o);
  }
  return out;
}

struct Socket {
  int fd = -1;
  std::string buf;
  explicit Socket(const std::string& path) {
    fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::strncpy(a.sun_path, path.c_str(), sizeof a.sun_path - 1);
    if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) throw std::runtime_error("cannot connect to " + path);
  }
  ~Socket() { ::close(fd); }
  std::string call(const std::string& line) {
    for (std::size_t at = 0; at < line.size();) {
      const ssize_t n = ::send(fd, line.data() + at, line.size() - at, MSG_NOSIGNAL);
      if (n <= 0) throw std::runtime_error("send failed");
      at += static_cast<std::size_t>(n);
    }
    char chunk[65536];
    for (;;) {
      const auto nl = buf.find('\n');
      if (nl != std::string::npos) {
        std::string reply = buf.substr(0, nl);
        buf.erase(0, nl + 1);
        return reply;
      }
      const ssize_t n = ::recv(fd, chunk, sizeof chunk, 0);
      if (n <= 0) throw std::runtime_error("the service closed the connection");
      buf.append(chunk, static_cast<std::size_t>(n));
    }
  }
};

long rss_kb(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
  return 0;
}

// The service from its start to its first plan reply (exact, full reply):
// started with the cache file evicted from the page cache (cold) or with the
// file in it (warm), then shut down with SIGTERM.
double service_first_reply(const std::string& cache, const std::string& sock, bool cold) {
  if (cold) bench::evict(cache);
  std::filesystem::remove(sock);
  std::vector<std::string> args = {TEAMGRASP_BIN, "serve", cache, "--socket", sock, "-q"};
  std::vector<char*> av;
  for (auto& a : args) av.push_back(a.data());
  av.push_back(nullptr);
  const auto t0 = Clock::now();
  pid_t pid = -1;
  if (::posix_spawn(&pid, av[0], nullptr, nullptr, av.data(), environ) != 0) throw std::runtime_error("cannot start the service");
  double t = -1;
  for (int k = 0; k < 50000 && t < 0; ++k) {  // poll every 0.2 ms, 10 s at most
    const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::strncpy(a.sun_path, sock.c_str(), sizeof a.sun_path - 1);
    const bool up = ::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
    ::close(fd);
    if (!up) {
      std::this_thread::sleep_for(std::chrono::microseconds(200));
      continue;
    }
    Socket s(sock);
    s.call(R"({"algorithm": "exact"})" "\n");
    t = since(t0);
  }
  ::kill(pid, SIGTERM);
  int status = 0;
  ::waitpid(pid, &status, 0);
  if (t < 0) throw std::runtime_error("the service did not answer within 10 s");
  return t;
}

}  // namespace

// What the measurements share: the cache, its Planner, the request counts and the report.
struct PlannerBench {
  const std::string& cache;
  const Planner& planner;
  int requests;
  nlohmann::json& report;
  Request exact;

  // ---- the library, one thread: the request and its plan file's text ----
  void library() const {
  for (int k = 0; k < 20; ++k) planner.plan(exact).to_json();
  std::vector<double> lat;
  for (int k = 0; k < requests; ++k) {
    const auto t0 = Clock::now();
    const std::string text = planner.plan(exact).to_json();
    lat.push_back(since(t0));
  }
  const Pct lib = percentiles(lat);
  std::printf("planner on %s (%d requests each)\n", cache.c_str(), requests);
  std::printf("  library, exact, plan file text, 1 thread     %s\n", show(lib).c_str());
  report["library_exact"] = to_json(lib);
  for (int threads : {1, 2, 4}) {
    const auto t0 = Clock::now();
    std::vector<std::thread> ts;
    for (int t = 0; t < threads; ++t)
      ts.emplace_back([&] {
        for (int k = 0; k < requests / threads; ++k) planner.plan(exact).to_json();
      });
    for (auto& t : ts) t.join();
    const double rps = (requests / threads * threads) / since(t0);
    std::printf("  library throughput, %d thread(s)              %.0f requests/s\n", threads, rps);
    report["library_rps_" + std::to_string(threads)] = rps;
  }
  }

  // ---- the cost of each change ----
  void change_costs() const {
  auto changes_cost = [&](const std::string& name, const Changes& ch) {
    Request q = exact;
    q.changes = ch;
    std::vector<double> total, apply;
    Result last;
    for (int k = 0; k < std::min(requests, 200); ++k) {
      const auto t0 = Clock::now();
      last = planner.plan(q);
      last.to_json();
      total.push_back(since(t0));
      apply.push_back(last.changes.seconds);
    }
    const Pct pt = percentiles(total), pa = percentiles(apply);
    std::printf("  %-28s request %s; the changes %s; %llu values masked, %s\n", name.c_str(), show(pt).c_str(),
                show(pa).c_str(), static_cast<unsigned long long>(last.changes.masked_by_obstacles + last.changes.excluded),
                to_string(last.status));
    report["changes"][name] = {{"request", to_json(pt)}, {"apply", to_json(pa)},
                               {"masked", last.changes.masked_by_obstacles + last.changes.excluded}, {"status", to_string(last.status)}};
  };
  {
    Changes c;
    c.unavailable = {planner.robots().back().name};
    changes_cost("1 robot unavailable", c);
    const auto vars = planner.variables();
    for (int n : {10, 100}) {
      Changes x;
      std::mt19937_64 rng(n);
      for (int k = 0; k < n; ++k) {
        const auto& v = vars[rng() % vars.size()];
        x.excluded.push_back({v.first, static_cast<std::int64_t>(rng() % v.second)});
      }
      changes_cost(std::to_string(n) + " values excluded", x);
    }
    for (int n : {1, 10, 100}) {
      Changes b;
      b.obstacles = boxes_for(cache, n, 7);
      changes_cost(std::to_string(n) + " obstacle boxes", b);
    }
  }
  }

  // ---- cancellation: a long anytime search stopped at a random moment ----
  void cancellation() const {
  {
    std::vector<double> lag;
    std::mt19937_64 rng(3);
    for (int k = 0; k < 20; ++k) {
      std::stop_source stop;
      Request q;
      q.algorithm = Algorithm::Anytime;
      q.time_limit = 30;
      q.stop = stop.get_token();
      Clock::time_point asked;
      std::thread stopper([&] {
        std::this_thread::sleep_for(std::chrono::microseconds(2000 + rng() % 20000));
        asked = Clock::now();
        stop.request_stop();
      });
      const Result r = planner.plan(q);
      const auto done = Clock::now();
      stopper.join();
      if (r.termination == Termination::Cancelled) lag.push_back(std::chrono::duration<double>(done - asked).count());
    }
    if (!lag.empty()) {
      const Pct pc = percentiles(lag);
      std::printf("  cancellation (stop to return, %zu of 20)     %s\n", lag.size(), show(pc).c_str());
      report["cancellation"] = to_json(pc);
    } else {
      std::printf("  cancellation: every anytime search ended before its stop (the search is too short here)\n");
    }
  }
  }

  // ---- the service: latency, clients, obstacle boxes, memory, shutdown ----
  void service(const std::string& sock) const {
  std::filesystem::remove(sock);
  std::vector<std::string> args = {TEAMGRASP_BIN, "serve", cache, "--socket", sock, "-q"};
  std::vector<char*> av;
  for (auto& a : args) av.push_back(a.data());
  av.push_back(nullptr);
  pid_t pid = -1;
  if (::posix_spawn(&pid, av[0], nullptr, nullptr, av.data(), environ) != 0) throw std::runtime_error("cannot start the service");
  for (int k = 0; k < 500 && !std::filesystem::exists(sock); ++k) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  const std::string full = R"({"algorithm": "exact"})" "\n";
  {
    Socket s(sock);
    for (int k = 0; k < 20; ++k) s.call(full);
    std::vector<double> sl;
    for (int k = 0; k < requests; ++k) {
      const auto t0 = Clock::now();
      s.call(full);
      sl.push_back(since(t0));
    }
    const Pct ps = percentiles(sl);
    std::printf("  service, exact, full reply, 1 client         %s\n", show(ps).c_str());
    report["service_exact"] = to_json(ps);
  }
  for (int clients : {1, 2, 4}) {
    std::vector<std::vector<double>> per(clients);
    const auto t0 = Clock::now();
    std::vector<std::thread> ts;
    for (int c = 0; c < clients; ++c)
      ts.emplace_back([&, c] {
        Socket s(sock);
        for (int k = 0; k < requests / clients; ++k) {
          const auto a = Clock::now();
          s.call(full);
          per[c].push_back(since(a));
        }
      });
    for (auto& t : ts) t.join();
    const double rps = (requests / clients * clients) / since(t0);
    std::vector<double> all;
    for (auto& p : per) all.insert(all.end(), p.begin(), p.end());
    const Pct pc = percentiles(all);
    std::printf("  service, %d client(s)                         %.0f requests/s, %s\n", clients, rps, show(pc).c_str());
    report["service_clients_" + std::to_string(clients)] = {{"rps", rps}, {"latency", to_json(pc)}};
  }
  {
    Socket s(sock);
    const std::string boxes_req = [&] {
      nlohmann::json j{{"algorithm", "exact"}, {"reply", "summary"}, {"changes", {{"obstacles", nlohmann::json::array()}}}};
      for (const auto& b : boxes_for(cache, 10, 7)) j["changes"]["obstacles"].push_back({{"size", b.size}, {"pose", b.pose}});
      return j.dump() + "\n";
    }();
    std::vector<double> sl;
    for (int k = 0; k < std::min(requests, 200); ++k) {
      const auto t0 = Clock::now();
      s.call(boxes_req);
      sl.push_back(since(t0));
    }
    const Pct pb = percentiles(sl);
    std::printf("  service, 10 obstacle boxes, summary reply    %s\n", show(pb).c_str());
    report["service_10_boxes"] = to_json(pb);
    const long before = rss_kb(pid);
    const int many = 10 * requests;
    for (int k = 0; k < many; ++k) s.call(k % 2 ? full : boxes_req);
    const long after = rss_kb(pid);
    std::printf("  service resident memory over %d requests %ld kB -> %ld kB (%+ld kB)\n", many, before, after, after - before);
    report["service_rss_kb"] = {{"before", before}, {"after", after}, {"requests", many}};
  }
  ::kill(pid, SIGTERM);
  int status = 0;
  ::waitpid(pid, &status, 0);
  std::printf("  service shutdown on SIGTERM: exit %d, socket %s\n", WIFEXITED(status) ? WEXITSTATUS(status) : -1,
              std::filesystem::exists(sock) ? "left behind" : "removed");
  }

  void service_first_replies(const std::string& sock) const {
  {
    // Start to first reply, cold and warm, interleaved (5 of each).
    std::vector<double> cold, warm;
    for (int k = 0; k < 5; ++k) {
      cold.push_back(service_first_reply(cache, sock, true));
      warm.push_back(service_first_reply(cache, sock, false));
    }
    const auto sc = bench::summarize(cold), sw = bench::summarize(warm);
    std::printf("  service start to first reply: cold (cache evicted) %s, warm %s\n", bench::show(sc, "s").c_str(),
                bench::show(sw, "s").c_str());
    report["service_first_reply"] = {{"cold_s", bench::to_json(sc)}, {"warm_s", bench::to_json(sw)},
                                     {"evicted_with", "posix_fadvise(POSIX_FADV_DONTNEED)"}};
  }
  }
};

int main(int argc, char** argv) {
  CLI::App app{"bench_planner: the online planner object and the planning service on one cache"};
  std::string cache, out = "bench-out";
  int requests = 1000;
  bool first_reply_only = false;
  app.add_option("--cache", cache, "cache file (teamgrasp precompute)")->required();
  app.add_flag("--first-reply-only", first_reply_only,
               "only the service's start to its first reply, cold and warm (not the Planner, the changes or the clients)");
  app.add_option("--requests", requests, "requests per latency measurement")->check(CLI::PositiveNumber)->capture_default_str();
  app.add_option("--out", out, "folder for planner.json")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  try {
    std::filesystem::create_directories(out);
    nlohmann::json report{{"bench", "planner"}, {"context", bench::context()}, {"cache", cache}, {"requests", requests}};
    const Planner planner(cache);
    PlannerBench b{cache, planner, requests, report, {}};
    b.exact.algorithm = Algorithm::Exact;
    b.exact.threads = 1;
    // The socket in a short folder of its own: a Unix socket's path has at
    // most 107 bytes, and --out may be deep.
    char sock_dir[] = "/tmp/tgbench-XXXXXX";
    if (::mkdtemp(sock_dir) == nullptr) throw std::runtime_error(std::string("mkdtemp: ") + std::strerror(errno));
    const std::string sock = std::string(sock_dir) + "/bench.sock";
    struct RemoveDir {
      std::string dir;
      ~RemoveDir() {
        std::error_code ec;
        std::filesystem::remove_all(dir, ec);
      }
    } remove_dir{sock_dir};
    if (!first_reply_only) {
      b.library();
      b.change_costs();
      b.cancellation();
      b.service(sock);
    }
    b.service_first_replies(sock);
    bench::write_json(out + "/planner.json", report);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_planner: error: %s\n", e.what());
    return 3;
  }
}
