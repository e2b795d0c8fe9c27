#pragma once
// Helpers shared by the test suites: run the CLI, make temporary folders.
#include <nlohmann/json.hpp>
#include <string>

namespace teamgrasp::test {

struct CliResult {
  int exit_code = -1;
  std::string output;  // stdout and stderr together
};

/// Runs build/bin/teamgrasp with the given argument string (shell-quoted by
/// the caller) and captures its output.
CliResult run_cli(const std::string& args);
/// The command the tests run: TEAMGRASP_TEST_CLI when set (another build,
/// such as the sanitizer build of scripts/asan-long-arms.sh), else the build's.
std::string cli_path();

/// A fresh empty folder under the system temp dir, removed at exit.
std::string make_temp_dir(const std::string& tag);

/// Path of a file in the source tree.
std::string source_path(const std::string& rel);

nlohmann::json read_json(const std::string& path);
void write_text(const std::string& path, const std::string& text);
/// The bytes of a file ("" when it cannot be read).
std::string read_file(const std::string& path);

}  // namespace teamgrasp::test
