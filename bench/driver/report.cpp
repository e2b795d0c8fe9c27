#include "report.hpp"

#include "formats/atomic_write.hpp"

#include <sys/utsname.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <iomanip>
#include <sys/wait.h>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace teamgrasp::bench {

Summary summarize(std::vector<double> v) {
  Summary s;
  s.n = v.size();
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  s.min = v.front();
  s.max = v.back();
  s.median = v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
  double sum = 0;
  for (double x : v) sum += x;
  s.mean = sum / v.size();
  double ss = 0;
  for (double x : v) ss += (x - s.mean) * (x - s.mean);
  s.stddev = v.size() > 1 ? std::sqrt(ss / (v.size() - 1)) : 0;
  return s;
}

nlohmann::json to_json(const Summary& s) {
  return {{"n", s.n}, {"mean", s.mean}, {"stddev", s.stddev}, {"median", s.median}, {"min", s.min}, {"max", s.max}};
}

std::string show(const Summary& s, const char* unit) {
  char buf[160];
  std::snprintf(buf, sizeof buf, "%.4g %s (%.4g..%.4g)", s.median, unit, s.min, s.max);
  return buf;
}

nlohmann::json context() {
  nlohmann::json c;
  struct utsname u;
  if (uname(&u) == 0) c["kernel"] = std::string(u.sysname) + " " + u.release + " " + u.machine;
  std::ifstream cpu("/proc/cpuinfo");
  for (std::string line; std::getline(cpu, line);)
    if (line.rfind("model name", 0) == 0) {
      c["cpu"] = line.substr(line.find(':') + 2);
      break;
    }
  c["hardware_threads"] = std::thread::hardware_concurrency();
  c["program_version"] = "0.1.0";
#ifdef NDEBUG
  c["build_type"] = "Release";
#else
  c["build_type"] = "Debug";
#endif
  std::time_t t = std::time(nullptr);
  char buf[64];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  c["date"] = buf;
  return c;
}

void write_text(const std::string& path, const std::string& text) { formats::write_file_atomically(path, text); }

void write_json(const std::string& path, const nlohmann::json& j) { write_text(path, j.dump(2) + "\n"); }

int run_command(const std::string& cmd, std::string* output) {
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  if (!p) return -1;
  std::array<char, 4096> buf{};
  std::string out;
  std::size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) out.append(buf.data(), n);
  const int st = pclose(p);
  if (output) *output = out;
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

std::string teamgrasp_exe() { return TEAMGRASP_BIN; }

namespace {
std::string esc(const std::string& s) {
  std::string o;
  for (char c : s) o += c == '<' ? "&lt;" : c == '>' ? "&gt;" : c == '&' ? "&amp;" : std::string(1, c);
  return o;
}

// The chart's geometry: its size and margins (px) and the data range shown
// (in log10 on a log axis), with the maps from data to pixels.
struct ChartFrame {
  static constexpr double W = 820, H = 460, L = 80, R = 270, T = 50, B = 60;
  bool logx = false, logy = false;
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  double fx(double v) const { return logx ? std::log10(std::max(v, 1e-9)) : v; }
  double fy(double v) const { return logy ? std::log10(std::max(v, 1e-9)) : v; }
  double X(double v) const { return L + (fx(v) - x0) / (x1 - x0) * (W - L - R); }
  double Y(double v) const { return H - B - (fy(v) - y0) / (y1 - y0) * (H - T - B); }
};

// The range of every point and error bar, padded; whole decades on log axes.
ChartFrame chart_frame(const std::vector<Series>& series, bool logx, bool logy) {
  ChartFrame f;
  f.logx = logx, f.logy = logy;
  double &x0 = f.x0, &x1 = f.x1, &y0 = f.y0, &y1 = f.y1;
  for (const auto& s : series)
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      const double ex = s.xerr.empty() ? 0 : s.xerr[i], ey = s.yerr.empty() ? 0 : s.yerr[i];
      x0 = std::min(x0, f.fx(std::max(s.x[i] - ex, logx ? s.x[i] * 0.5 : s.x[i] - ex)));
      x1 = std::max(x1, f.fx(s.x[i] + ex));
      y0 = std::min(y0, f.fy(s.y[i] - ey));
      y1 = std::max(y1, f.fy(s.y[i] + ey));
    }
  if (x0 > x1) x0 = 0, x1 = 1;
  if (y0 > y1) y0 = 0, y1 = 1;
  if (x1 - x0 < 1e-12) x0 -= 0.5, x1 += 0.5;
  if (y1 - y0 < 1e-12) y0 -= 0.5, y1 += 0.5;
  const double padx = 0.05 * (x1 - x0), pady = 0.08 * (y1 - y0);
  x0 -= padx, x1 += padx, y0 -= pady, y1 += pady;
  if (logx) x0 = std::floor(x0), x1 = std::ceil(x1);
  if (logy) y0 = std::floor(y0), y1 = std::ceil(y1);
  return f;
}

// Ticks: decades on log axes, integers on short integer axes, else 5 steps.
std::vector<double> ticks(double lo, double hi, bool log, bool integer) {
  std::vector<double> t;
  if (log || integer)
    for (double v = std::ceil(lo); v <= hi + 1e-9; v += 1) t.push_back(v);
  else
    for (int k = 0; k <= 5; ++k) t.push_back(lo + (hi - lo) * k / 5);
  return t;
}

std::string tick_label(double v, bool log) {
  if (std::abs(v) < 1e-12) v = 0;  // no "-0"
  std::ostringstream l;
  if (log) {
    const int e = static_cast<int>(std::lround(v));
    if (e >= -2 && e <= 3) l << std::pow(10.0, e);
    else l << "1e" << e;
  } else {
    l << std::setprecision(3) << v;
  }
  return l.str();
}

// The background, title, plot box, ticks and axis labels.
void draw_axes(std::ostream& o, const ChartFrame& f, const std::string& title, const std::string& xlabel,
               const std::string& ylabel) {
  const double W = f.W, H = f.H, L = f.L, R = f.R, T = f.T, B = f.B;
  const double x0 = f.x0, x1 = f.x1, y0 = f.y0, y1 = f.y1;
  o << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << W << "\" height=\"" << H
    << "\" font-family=\"DejaVu Sans, Arial, sans-serif\" font-size=\"13\">\n";
  o << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  o << "<text x=\"" << W / 2 << "\" y=\"28\" text-anchor=\"middle\" font-size=\"16\">" << esc(title) << "</text>\n";
  o << "<rect x=\"" << L << "\" y=\"" << T << "\" width=\"" << W - L - R << "\" height=\"" << H - T - B
    << "\" fill=\"none\" stroke=\"#444\"/>\n";
  for (double v : ticks(x0, x1, f.logx, false)) {
    const double px = L + (v - x0) / (x1 - x0) * (W - L - R);
    o << "<line x1=\"" << px << "\" y1=\"" << H - B << "\" x2=\"" << px << "\" y2=\"" << H - B + 5 << "\" stroke=\"#444\"/>\n";
    o << "<text x=\"" << px << "\" y=\"" << H - B + 20 << "\" text-anchor=\"middle\">" << tick_label(v, f.logx) << "</text>\n";
  }
  const bool integer_y = !f.logy && y1 - y0 <= 12;
  for (double v : ticks(y0, y1, f.logy, integer_y)) {
    const double py = H - B - (v - y0) / (y1 - y0) * (H - T - B);
    o << "<line x1=\"" << L - 5 << "\" y1=\"" << py << "\" x2=\"" << L << "\" y2=\"" << py << "\" stroke=\"#444\"/>\n";
    o << "<text x=\"" << L - 8 << "\" y=\"" << py + 4 << "\" text-anchor=\"end\">" << tick_label(v, f.logy) << "</text>\n";
  }
  o << "<text x=\"" << (L + W - R) / 2 << "\" y=\"" << H - 15 << "\" text-anchor=\"middle\">" << esc(xlabel) << "</text>\n";
  o << "<text x=\"20\" y=\"" << (T + H - B) / 2 << "\" text-anchor=\"middle\" transform=\"rotate(-90 20 "
    << (T + H - B) / 2 << ")\">" << esc(ylabel) << "</text>\n";
}

// Point i of a series: its error bars, then its dot.
void draw_point(std::ostream& o, const ChartFrame& f, const Series& s, std::size_t i) {
  const double px = f.X(s.x[i]), py = f.Y(s.y[i]);
  if (!s.xerr.empty() && s.xerr[i] > 0) {
    const double a = f.X(f.logx ? std::max(s.x[i] - s.xerr[i], s.x[i] * 0.1) : s.x[i] - s.xerr[i]), b = f.X(s.x[i] + s.xerr[i]);
    o << "<line x1=\"" << a << "\" y1=\"" << py << "\" x2=\"" << b << "\" y2=\"" << py << "\" stroke=\"" << s.colour
      << "\"/><line x1=\"" << a << "\" y1=\"" << py - 5 << "\" x2=\"" << a << "\" y2=\"" << py + 5 << "\" stroke=\""
      << s.colour << "\"/><line x1=\"" << b << "\" y1=\"" << py - 5 << "\" x2=\"" << b << "\" y2=\"" << py + 5
      << "\" stroke=\"" << s.colour << "\"/>\n";
  }
  if (!s.yerr.empty() && s.yerr[i] > 0)
    o << "<line x1=\"" << px << "\" y1=\"" << f.Y(s.y[i] - s.yerr[i]) << "\" x2=\"" << px << "\" y2=\""
      << f.Y(s.y[i] + s.yerr[i]) << "\" stroke=\"" << s.colour << "\"/>\n";
  o << "<circle cx=\"" << px << "\" cy=\"" << py << "\" r=\"4\" fill=\"" << s.colour << "\"/>\n";
}

// A series: its line (when it has one), its points, its legend entry (the legend-th).
void draw_series(std::ostream& o, const ChartFrame& f, const Series& s, int legend) {
  if (s.lines && s.x.size() > 1) {
    o << "<polyline fill=\"none\" stroke=\"" << s.colour << "\" stroke-width=\"2\" points=\"";
    for (std::size_t i = 0; i < s.x.size(); ++i) o << f.X(s.x[i]) << "," << f.Y(s.y[i]) << " ";
    o << "\"/>\n";
  }
  for (std::size_t i = 0; i < s.x.size(); ++i) draw_point(o, f, s, i);
  const double ly = f.T + 15 + 22 * legend;
  o << "<rect x=\"" << f.W - f.R + 15 << "\" y=\"" << ly - 10 << "\" width=\"14\" height=\"14\" fill=\"" << s.colour
    << "\"/><text x=\"" << f.W - f.R + 35 << "\" y=\"" << ly + 2 << "\">" << esc(s.name) << "</text>\n";
}

}  // namespace

std::string svg_chart(const std::string& title, const std::string& xlabel, const std::string& ylabel,
                      const std::vector<Series>& series, bool logx, bool logy) {
  const ChartFrame f = chart_frame(series, logx, logy);
  std::ostringstream o;
  o.precision(6);
  draw_axes(o, f, title, xlabel, ylabel);
  int legend = 0;
  for (const auto& s : series) draw_series(o, f, s, legend++);
  o << "</svg>\n";
  return o.str();
}

bool svg_to_png(const std::string& svg, const std::string& png) {
  if (run_command("command -v rsvg-convert > /dev/null") != 0) return false;
  return run_command("rsvg-convert -o '" + png + "' '" + svg + "'") == 0;
}

}  // namespace teamgrasp::bench
