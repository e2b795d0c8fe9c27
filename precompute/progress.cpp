#include "precompute/progress.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace teamgrasp::precompute {

void ProgressMeter::stage(const std::string& name, double total, const std::string& what, const std::string& hint) {
  {
    std::lock_guard<std::mutex> lock(m_);
    stage_ = name;
    what_ = what;
    hint_ = hint;
    ++index_;
    total_ = total > 0 ? total : 1;
    stage_start_ = Clock::now();
    done_.store(0, std::memory_order_relaxed);
  }
  if (on_stage) on_stage(read());
}

ProgressMeter::State ProgressMeter::read() const {
  std::lock_guard<std::mutex> lock(m_);
  State s;
  s.stage = stage_;
  s.what = what_;
  s.hint = hint_;
  s.index = index_;
  s.fraction = std::clamp(done_.load(std::memory_order_relaxed) / total_, 0.0, 1.0);
  const auto now = Clock::now();
  s.stage_seconds = std::chrono::duration<double>(now - stage_start_).count();
  s.total_seconds = std::chrono::duration<double>(now - start_).count();
  return s;
}

namespace {

std::string seconds(double s) {
  char b[32];
  if (s < 90) std::snprintf(b, sizeof b, "%.0f s", std::max(0.0, s));
  else if (s < 5400) std::snprintf(b, sizeof b, "%.1f min", s / 60);
  else std::snprintf(b, sizeof b, "%.1f h", s / 3600);
  return b;
}

}  // namespace

std::string describe(const ProgressMeter::State& s, bool with_estimate) {
  std::string line = s.stage;
  if (!with_estimate) return line + (s.what.empty() ? "" : " (" + s.what + ")") + (s.hint.empty() ? "" : "; " + s.hint);
  char pct[32];
  std::snprintf(pct, sizeof pct, ": %.0f %%", std::floor(100 * s.fraction));
  line += pct;
  if (!s.what.empty()) line += " (" + s.what + ")";
  line += ", " + seconds(s.stage_seconds) + " in the stage";
  if (s.fraction >= 0.02 && s.fraction < 1)
    line += ", about " + seconds(s.stage_seconds * (1 - s.fraction) / s.fraction) + " left in it";
  else if (s.fraction < 0.02)
    line += ", too early for an estimate";
  return line + "; " + seconds(s.total_seconds) + " in all";
}

ProgressLog::ProgressLog(ProgressMeter& meter, double interval_s, std::function<void(const std::string&)> write)
    : meter_(meter), write_(std::move(write)) {
  const auto period = std::chrono::duration<double>(std::max(0.05, interval_s));
  thread_ = std::thread([this, period] {
    std::unique_lock<std::mutex> lock(m_);
    while (!cv_.wait_for(lock, period, [this] { return stop_; })) write_locked();
  });
  meter_.on_stage = [this](const ProgressMeter::State& s) {
    std::lock_guard<std::mutex> lock(m_);
    write_("stage " + std::to_string(s.index) + ": " + describe(s, false));
  };
}

void ProgressLog::write_now() {
  std::lock_guard<std::mutex> lock(m_);
  write_locked();
}

void ProgressLog::write_locked() {
  const auto s = meter_.read();
  if (!s.stage.empty()) write_(describe(s, true));
}

ProgressLog::~ProgressLog() {
  meter_.on_stage = nullptr;
  {
    std::lock_guard<std::mutex> lock(m_);
    stop_ = true;
  }
  cv_.notify_all();
  thread_.join();
}

}  // namespace teamgrasp::precompute
