#pragma once
/// \file Where a long precompute stands, for progress lines that a log can
/// read: the stage in progress, the fraction of it done, and a reporter that
/// writes a line when a stage begins and a periodic line with an estimate of
/// the stage's time left (used by `teamgrasp precompute` when stderr is not a
/// terminal).
///
/// The stages write the meter (ProgressMeter::stage from the calling thread,
/// ProgressMeter::add from any worker); the reporter reads it from its own
/// thread. The meter never changes what the precompute computes.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <string>
#include <thread>

namespace teamgrasp::precompute {

class ProgressMeter {
 public:
  /// A new stage of `total` units (any positive scale; the fraction done is
  /// done / total). Calls the stage hook, if any, with the stage's name.
  /// `what` says what the units are ("12 variables"); `hint`, shown once at
  /// the stage's start, what the user may do about it.
  void stage(const std::string& name, double total, const std::string& what = {}, const std::string& hint = {});
  /// `units` more of the stage done (thread-safe, lock-free).
  void add(double units) { done_.fetch_add(units, std::memory_order_relaxed); }
  /// The stage's done units set outright (from the thread that drives the stage).
  void set_done(double units) { done_.store(units, std::memory_order_relaxed); }

  struct State {
    std::string stage, what, hint;  ///< empty before the first stage
    int index = 0;            ///< stages begun so far
    double fraction = 0;      ///< 0..1
    double stage_seconds = 0, total_seconds = 0;
  };
  State read() const;

  /// Called (from the thread that begins it) with each new stage's state.
  std::function<void(const State&)> on_stage;

 private:
  using Clock = std::chrono::steady_clock;
  mutable std::mutex m_;
  std::string stage_, what_, hint_;
  int index_ = 0;
  double total_ = 1;
  Clock::time_point start_ = Clock::now(), stage_start_ = start_;
  std::atomic<double> done_{0};
};

/// One line of a state: "values: 37 % (12 variables), 14 s in the stage,
/// about 24 s left in it; 19 s in all". The estimate is the stage's pace so
/// far, given once 2 % of it is done.
std::string describe(const ProgressMeter::State& s, bool with_estimate);

/// Writes through `write` a line when a stage begins and, while one runs, a
/// line every `interval_s` seconds with its estimate; stops (and joins its
/// thread) when destroyed. One call of `write` per line, never two at once.
class ProgressLog {
 public:
  ProgressLog(ProgressMeter& meter, double interval_s, std::function<void(const std::string&)> write);
  ~ProgressLog();
  ProgressLog(const ProgressLog&) = delete;
  ProgressLog& operator=(const ProgressLog&) = delete;
  /// Writes the periodic line now (what the thread does every interval).
  void write_now();

 private:
  void write_locked();  // with m_ held

  ProgressMeter& meter_;
  std::function<void(const std::string&)> write_;
  std::mutex m_;
  std::condition_variable cv_;
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace teamgrasp::precompute
