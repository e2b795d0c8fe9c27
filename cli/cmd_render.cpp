// Placeholder while the renderer lands.
#include <CLI/CLI.hpp>
#include "cli/commands.hpp"
namespace teamgrasp::cli {
std::function<int()> add_render(CLI::App& app) {
  app.add_subcommand("render", "Ray-traced pictures of a plan (not built yet)");
  return [] { return int(kInternal); };
}
}  // namespace teamgrasp::cli
