#pragma once
/// \file Internal: the subcommands of the teamgrasp executable. Each one
/// registers its options on the CLI11 app and returns its exit code.
#include <functional>
#include <string>
#include <vector>

namespace CLI {
class App;
}

namespace teamgrasp::cli {

/// Exit codes of every subcommand (README.md, "Exit codes").
enum ExitCode : int { kOk = 0, kNoSolution = 1, kBadInput = 2, kInternal = 3 };

/// Registers `check` on app; the returned callback runs it.
std::function<int()> add_check(CLI::App& app);
std::function<int()> add_precompute(CLI::App& app);
std::function<int()> add_merge(CLI::App& app);
std::function<int()> add_inspect(CLI::App& app);
std::function<int()> add_plan(CLI::App& app);
std::function<int()> add_validate(CLI::App& app);
std::function<int()> add_export(CLI::App& app);
std::function<int()> add_render(CLI::App& app);
std::function<int()> add_view(CLI::App& app);
std::function<int()> add_serve(CLI::App& app);
std::function<int()> add_motion(CLI::App& app);

}  // namespace teamgrasp::cli
