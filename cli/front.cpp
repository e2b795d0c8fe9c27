// teamgrasp: the command-line tool's entry point. `teamgrasp plan` (the
// online planner) runs here, in an executable that links the planner, the
// cache reader and the plan writer only, so that a plan from a cache costs no
// loading of the offline stages' libraries (Embree, Ceres, OctoMap, assimp,
// FCL, urdfdom, libpng, FreeType, TBB). Every other command line (the other
// subcommands, --help, --version) is handed unchanged to teamgrasp-offline,
// installed beside this executable, which has every subcommand.
#include <CLI/CLI.hpp>

#include <cerrno>
#include <climits>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <string>
#include <unistd.h>

#include "cli/commands.hpp"
#include "cli/guard.hpp"

namespace {

// The folder of this executable (/proc/self/exe, so that PATH look-ups and
// symbolic links lead to the real file's neighbour).
std::string own_folder() {
  char buf[PATH_MAX];
  const ssize_t n = ::readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n <= 0) return "";
  const std::string self(buf, static_cast<std::size_t>(n));
  const auto slash = self.rfind('/');
  return slash == std::string::npos ? "." : self.substr(0, slash);
}

// The subcommand: the first argument that is not an option.
std::string subcommand(int argc, char** argv) {
  for (int i = 1; i < argc; ++i)
    if (argv[i][0] != '-') return argv[i];
  return "";
}

}  // namespace

int main(int argc, char** argv) {
  using namespace teamgrasp::cli;
  if (subcommand(argc, argv) != "plan") {
    const std::string offline = own_folder() + "/teamgrasp-offline";
    ::execv(offline.c_str(), argv);
    std::cerr << "teamgrasp: internal error: cannot run " << offline << " (" << std::strerror(errno)
              << "): every subcommand but plan lives there; reinstall teamgrasp\n";
    return kInternal;
  }
  CLI::App app{"teamgrasp: multi-robot grasp planning for sequential assembly operations"};
  app.require_subcommand(1);
  const auto run_plan = add_plan(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : kBadInput;
  }
  return run_guarded(run_plan);
}
