// `teamgrasp serve CACHE... --socket PATH`: the planning service.
#include <CLI/CLI.hpp>
#include <iostream>
#include <memory>

#include "cli/commands.hpp"
#include "formats/cache.hpp"
#include "planner/service.hpp"
#include "teamgrasp/planner.hpp"

namespace teamgrasp::cli {

std::function<int()> add_serve(CLI::App& app) {
  struct Args {
    std::vector<std::string> caches;
    std::string socket;
    double max_time_limit = 60;
    int max_in_flight = 16;
    bool quiet = false;
  };
  auto a = std::make_shared<Args>();
  auto* cmd = app.add_subcommand(
      "serve",
      "Planning service: keeps caches open and answers plan requests from many clients over a Unix socket, one JSON "
      "object per line (formats/README.md, \"Service protocol\"); SIGTERM or SIGINT shut it down cleanly");
  cmd->add_option("caches", a->caches, "cache files (.tgc) to serve; a request names one by path, file name or index")->required();
  cmd->add_option("--socket", a->socket,
                  "Unix socket path to listen on; a stale socket file (nothing listening) is replaced, any other existing file refused")
      ->required();
  cmd->add_option("--max-time-limit", a->max_time_limit, "seconds: a request's time limit is capped here")->check(CLI::PositiveNumber);
  cmd->add_option("--max-in-flight", a->max_in_flight, "plan requests per connection running at once")->check(CLI::Range(1, 1024));
  cmd->add_flag("-q,--quiet", a->quiet, "no log lines on stderr");
  return [a]() -> int {
    ServiceOptions opt;
    opt.socket = a->socket;
    opt.caches = a->caches;
    opt.max_time_limit = a->max_time_limit;
    opt.max_in_flight = a->max_in_flight;
    if (!a->quiet) opt.log = [](const std::string& s) { std::cerr << "serve      " << s << std::endl; };
    std::unique_ptr<Service> service;
    try {
      service = std::make_unique<Service>(opt);
    } catch (const Error& e) {
      throw formats::CacheError(e.what());
    } catch (const std::runtime_error& e) {
      std::cerr << "teamgrasp: error: " << e.what() << "\n";
      return kBadInput;
    }
    service->run(true);
    return kOk;
  };
}

}  // namespace teamgrasp::cli
