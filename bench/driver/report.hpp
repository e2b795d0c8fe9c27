#pragma once
// Internal to teamgrasp-bench: statistics, run context, JSON and SVG output.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace teamgrasp::bench {

struct Summary {
  std::size_t n = 0;
  double mean = 0, stddev = 0, median = 0, min = 0, max = 0;
};
Summary summarize(std::vector<double> v);
nlohmann::json to_json(const Summary& s);
/// "median (spread min..max)" with a unit.
std::string show(const Summary& s, const char* unit = "s");

/// Seed-free context of a run: machine, build, program version, date.
nlohmann::json context();
/// Writes JSON (temporary file, then rename).
void write_json(const std::string& path, const nlohmann::json& j);
void write_text(const std::string& path, const std::string& text);

/// Runs a command, returns its exit code and output (stdout and stderr).
int run_command(const std::string& cmd, std::string* output = nullptr);
/// Path of the teamgrasp executable built with this program.
std::string teamgrasp_exe();

/// A small SVG line/point chart with error bars, drawn from data.
struct Series {
  std::string name, colour;
  std::vector<double> x, y, xerr, yerr;  // errors may be empty
  bool lines = true;
};
std::string svg_chart(const std::string& title, const std::string& xlabel, const std::string& ylabel,
                      const std::vector<Series>& series, bool logx, bool logy);
/// Converts SVG to PNG with rsvg-convert when it is installed; returns whether it did.
bool svg_to_png(const std::string& svg_path, const std::string& png_path);

}  // namespace teamgrasp::bench
