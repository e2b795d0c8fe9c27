// The Planner of <teamgrasp/planner.hpp>: one cache, many requests.
#include "teamgrasp/planner.hpp"

#include <atomic>
#include <chrono>
#include <cmath>
#include <map>
#include <mutex>
#include <optional>

#include "formats/cache.hpp"
#include "formats/error.hpp"
#include "planner/csp.hpp"
#include "planner/obstacles.hpp"
#include "planner/plan_file.hpp"
#include "planner/solver.hpp"
#include "planner/team.hpp"

namespace teamgrasp {

namespace {

using Clock = std::chrono::steady_clock;

constexpr const char* kAlgorithmNames[] = {"anytime", "exact", "naive", "portfolio", "all-regrasps"};

Termination termination_of(const std::string& words, bool cancelled, bool by_callback, Status status) {
  if (words == "infeasible") return Termination::Infeasible;
  if (words == "optimum proven") return Termination::OptimumProven;
  if (by_callback) return Termination::StoppedByCallback;
  if (cancelled) return Termination::Cancelled;
  if (words == "all-regrasps plan") return Termination::AllRegraspsPlan;
  if (words == "all transfers kept") return Termination::OptimumProven;
  if (words == "transfer sets exhausted" || words == "exhausted" || words == "local search exhausted")
    return status == Status::Optimal ? Termination::OptimumProven : Termination::SearchExhausted;
  if (words == "stopped") return Termination::Cancelled;
  return Termination::TimeLimit;
}

Status status_of(planner::PlanStatus s) {
  switch (s) {
    case planner::PlanStatus::Optimal: return Status::Optimal;
    case planner::PlanStatus::BestFound: return Status::BestFound;
    case planner::PlanStatus::Infeasible: return Status::Infeasible;
    case planner::PlanStatus::NoPlan: return Status::NoPlan;
  }
  return Status::NoPlan;
}

// The keep set of variable v, every value kept until a change takes some
// out; `keep` is sized on first use (empty: every value of every variable).
planner::Bitset& keep_of(std::vector<planner::Bitset>& keep, const planner::Csp& csp, int v) {
  if (keep.empty()) keep.resize(csp.variable_count());
  if (keep[v].size() == 0) keep[v] = planner::Bitset(csp.variable(v).size, true);
  return keep[v];
}

}  // namespace

const char* to_string(Algorithm a) { return kAlgorithmNames[static_cast<int>(a)]; }

std::optional<Algorithm> parse_algorithm(std::string_view name) {
  for (int k = 0; k < 5; ++k)
    if (name == kAlgorithmNames[k]) return static_cast<Algorithm>(k);
  return std::nullopt;
}

const char* to_string(Termination t) {
  switch (t) {
    case Termination::OptimumProven: return "optimum proven";
    case Termination::Infeasible: return "infeasible";
    case Termination::TimeLimit: return "time limit";
    case Termination::Cancelled: return "cancelled";
    case Termination::StoppedByCallback: return "stopped by the callback";
    case Termination::SearchExhausted: return "search exhausted";
    case Termination::AllRegraspsPlan: return "all-regrasps plan";
  }
  return "?";
}

const char* to_string(Status s) {
  switch (s) {
    case Status::Optimal: return "optimal";
    case Status::BestFound: return "best_found";
    case Status::Infeasible: return "infeasible";
    case Status::NoPlan: return "no_plan";
  }
  return "?";
}

Error::Error(std::string file, std::string reason)
    : std::runtime_error(file + ": " + reason), file_(std::move(file)), reason_(std::move(reason)) {}

std::string Result::to_json() const { return formats::plan_to_json(plan); }

struct Planner::Impl {
  std::string path;
  formats::CacheReader reader;
  formats::CacheView view;  // every structural check, once
  planner::Csp csp;
  std::optional<planner::CellGeometry> geometry;
  mutable planner::TablePool pool;  // the restricted CSPs' tables, reused request after request
  std::map<std::string, std::pair<int, int>> robot_by_name;  // name -> (type, number)
  std::map<std::string, int> variable_by_name;

  explicit Impl(const std::string& p)
      : path(p), reader(formats::CacheReader::open(p)), view(reader), csp(planner::Csp::from_cache(view)) {
    geometry = planner::CellGeometry::from_cache(view, csp);
    for (int t = 0; t < csp.type_count(); ++t)
      for (int k = 0; k < csp.team_type(t).count; ++k)
        robot_by_name[planner::robot_id(csp, csp.team_type(t).first_index + k).name] = {t, k};
    for (int v = 0; v < csp.variable_count(); ++v) variable_by_name[csp.variable(v).name] = v;
  }

  [[noreturn]] void fail(const std::string& why) const { throw Error(path, why); }

  std::string robot_list() const {
    std::string s;
    for (const auto& [name, _] : robot_by_name) s += (s.empty() ? "" : ", ") + name;
    return s;
  }

  // ---- a request, step by step (Planner::plan) ----

  // The request's own limits.
  void check(const Request& req) const {
    if (!(req.time_limit > 0) || !std::isfinite(req.time_limit))
      fail("request: time_limit must be a positive number of seconds, got " + std::to_string(req.time_limit));
    if (req.threads < 1 || req.threads > 64) fail("request: threads must be 1..64, got " + std::to_string(req.threads));
  }

  // The robots that take no part: their numbers per type in `unavailable`.
  void take_unavailable(const Changes& changes, std::vector<std::vector<int>>& unavailable,
                        formats::PlanChanges& recorded, ChangeSummary& summary) const {
    for (const auto& name : changes.unavailable) {
      const auto it = robot_by_name.find(name);
      if (it == robot_by_name.end())
        fail("request: unavailable robot \"" + name + "\" is not in the team (" + robot_list() + ")");
      auto& list = unavailable[it->second.first];
      if (std::find(list.begin(), list.end(), it->second.second) != list.end())
        fail("request: robot \"" + name + "\" is listed as unavailable twice");
      list.push_back(it->second.second);
      recorded.unavailable.push_back(name);
      ++summary.robots_unavailable;
    }
  }

  // The excluded values, taken out of `keep`.
  void take_excluded(const Changes& changes, std::vector<planner::Bitset>& keep, formats::PlanChanges& recorded,
                     ChangeSummary& summary) const {
    for (const auto& x : changes.excluded) {
      const auto it = variable_by_name.find(x.variable);
      if (it == variable_by_name.end()) fail("request: excluded value of unknown variable \"" + x.variable + "\"");
      const int v = it->second;
      if (x.value < 0 || static_cast<std::uint64_t>(x.value) >= csp.variable(v).size)
        fail("request: excluded value " + std::to_string(x.value) + " of \"" + x.variable + "\" is not in 0.." +
             std::to_string(static_cast<std::int64_t>(csp.variable(v).size) - 1));
      auto& k = keep_of(keep, csp, v);
      if (k.test(static_cast<std::size_t>(x.value))) ++summary.excluded;
      k.reset(static_cast<std::size_t>(x.value));
      recorded.excluded.emplace_back(x.variable, x.value);
    }
  }

  // The values that touch an obstacle box, taken out of `keep`.
  void take_obstacles(const Changes& changes, std::vector<planner::Bitset>& keep, formats::PlanChanges& recorded,
                      ChangeSummary& summary) const {
    if (changes.obstacles.empty()) return;
    if (!geometry)
      fail("request: obstacle boxes need the robots' and parts' geometry, which this cache does not hold "
           "(made by an older precompute: run teamgrasp precompute again)");
    std::vector<planner::ObstacleBox> boxes;
    for (std::size_t k = 0; k < changes.obstacles.size(); ++k) {
      const auto& b = changes.obstacles[k];
      for (double s : b.size)
        if (!(s > 0) || !(s <= 1e6)) fail("request: obstacle " + std::to_string(k) + ": sizes must be in (0, 1e6] m");
      for (double p : b.pose)
        if (!std::isfinite(p) || std::abs(p) > 1e6) fail("request: obstacle " + std::to_string(k) + ": pose coordinates must be finite, within 1e6");
      boxes.push_back({b.size, b.pose});
      recorded.obstacles.push_back({b.size, b.pose});
    }
    const auto touching = geometry->touching(boxes);
    for (int v = 0; v < csp.variable_count(); ++v) {
      if (touching[v].none()) continue;
      auto& k = keep_of(keep, csp, v);
      for (std::size_t i = touching[v].find_first(); i < touching[v].size(); i = touching[v].find_next(i + 1))
        if (k.test(i)) {
          k.reset(i);
          ++summary.masked_by_obstacles;
        }
    }
  }

  // A variable left with no value: infeasible there, said plainly. False
  // when every variable has a value left.
  bool no_value_left(const planner::Csp& use, const Request& req, Result& out) const {
    for (int v = 0; v < use.variable_count(); ++v)
      if (use.variable(v).size == 0) {
        const int o = use.variable(v).operation;
        out.status = Status::Infeasible;
        out.termination = Termination::Infeasible;
        out.infeasible_operation = o;
        out.infeasible_operation_name = use.operation(o).name;
        out.reason = "operation \"" + use.operation(o).name + "\": no value of \"" + use.variable(v).name +
                     "\" is left (" + std::to_string(csp.variable(v).size) + " values, all excluded or touching an obstacle)";
        planner::PlanResult pr;
        pr.status = planner::PlanStatus::Infeasible;
        pr.reason = out.reason;
        pr.infeasible_operation = o;
        pr.termination = "infeasible";
        std::string error;
        planner::make_plan_file(view, use, pr, to_string(req.algorithm), req.seed, out.plan, error);
        return true;
      }
    return false;
  }

  // The search over `use`; `cancelled` and `by_callback` say whether the
  // caller's stop or the callback ended it.
  planner::PlanResult search(const planner::Csp& use, const Request& req, bool& cancelled, bool& by_callback) const {
    std::atomic<bool> cancel{false};
    by_callback = false;  // written under the recorder's lock
    std::stop_callback on_stop(req.stop, [&] { cancel.store(true, std::memory_order_relaxed); });
    planner::PlanOptions opt;
    opt.seed = req.seed;
    opt.time_limit = req.time_limit;
    opt.threads = req.threads;
    opt.cancel = &cancel;
    if (req.on_improvement)
      opt.on_improvement = [&](const planner::Improvement& imp) {
        if (!req.on_improvement({imp.seconds, imp.regrasps, imp.transfers, imp.algorithm})) {
          by_callback = true;
          cancel.store(true, std::memory_order_relaxed);
        }
      };
    planner::PlanResult res;
    try {
      res = planner::plan(use, to_string(req.algorithm), opt);
    } catch (const formats::CacheError& e) {
      fail(e.what());
    }
    cancelled = cancel.load() && !by_callback;
    return res;
  }

  // The search's result in the library's terms, and its plan file.
  void report(const planner::Csp& use, const Request& req, const planner::PlanResult& res, bool cancelled,
              bool by_callback, Result& out) const {
    out.status = status_of(res.status);
    out.termination = termination_of(res.termination, cancelled, by_callback, out.status);
    out.reason = res.reason;
    out.infeasible_operation = res.infeasible_operation;
    if (res.infeasible_operation >= 0) out.infeasible_operation_name = use.operation(res.infeasible_operation).name;
    out.time_to_first = res.time_to_first;
    out.time_to_best = res.time_to_best;
    out.total = res.total;
    for (const auto& t : res.threads)
      out.threads.push_back({t.algorithm, t.termination, t.seconds, t.stats.nodes, t.stats.steps, t.stats.searches,
                             t.stats.subproblems});
    for (const auto& imp : res.trace) out.trace.push_back({imp.seconds, imp.regrasps, imp.transfers, imp.algorithm});
    if (res.time_to_first >= 0) {
      out.regrasps = res.plan.regrasps;
      out.transfers = static_cast<int>(res.plan.transfers.size());
    }
    std::string error;
    try {
      if (!planner::make_plan_file(view, use, res, to_string(req.algorithm), req.seed, out.plan, error))
        fail("internal: the plan cannot be given robots: " + error);
    } catch (const formats::CacheError& e) {
      fail(e.what());
    }
    if (cancelled || by_callback) out.plan.termination = to_string(out.termination);
  }
};

Planner::Planner(const std::string& cache_path) {
  try {
    impl_ = std::make_unique<Impl>(cache_path);
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    // CacheError and InputError name the file already; the reason is the rest.
    std::string what = e.what();
    if (what.rfind(cache_path + ": ", 0) == 0) what = what.substr(cache_path.size() + 2);
    throw Error(cache_path, what);
  }
}
Planner::~Planner() = default;
Planner::Planner(Planner&&) noexcept = default;
Planner& Planner::operator=(Planner&&) noexcept = default;

const std::string& Planner::path() const { return impl_->path; }

std::vector<RobotInfo> Planner::robots() const {
  std::vector<RobotInfo> out;
  const auto& csp = impl_->csp;
  for (int i = 0; i < csp.team_size(); ++i) {
    const auto id = planner::robot_id(csp, i);
    out.push_back({id.name, csp.team_type(id.type).name, id.cache_index});
  }
  return out;
}

std::vector<std::pair<std::string, std::uint64_t>> Planner::variables() const {
  std::vector<std::pair<std::string, std::uint64_t>> out;
  for (int v = 0; v < impl_->csp.variable_count(); ++v) out.emplace_back(impl_->csp.variable(v).name, impl_->csp.variable(v).size);
  return out;
}

std::vector<std::string> Planner::operations() const {
  std::vector<std::string> out;
  for (int o = 0; o < impl_->csp.operation_count(); ++o) out.push_back(impl_->csp.operation(o).name);
  return out;
}

bool Planner::has_geometry() const { return impl_->geometry.has_value(); }

Result Planner::plan(const Request& req) const {
  const Impl& I = *impl_;
  const planner::Csp& csp = I.csp;
  I.check(req);
  const auto t0 = Clock::now();
  Result out;
  formats::PlanChanges recorded;

  // ---- the changes ----
  std::vector<std::vector<int>> unavailable(csp.type_count());
  std::vector<planner::Bitset> keep;
  I.take_unavailable(req.changes, unavailable, recorded, out.changes);
  I.take_excluded(req.changes, keep, recorded, out.changes);
  I.take_obstacles(req.changes, keep, recorded, out.changes);
  for (int v = 0; v < csp.variable_count(); ++v) out.changes.values += csp.variable(v).size;
  std::optional<planner::Csp> restricted;
  if (!req.changes.empty()) restricted.emplace(csp.restricted(keep, unavailable, &I.pool));
  const planner::Csp& use = restricted ? *restricted : csp;
  out.changes.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  if (I.no_value_left(use, req, out)) {
    out.plan.changes = recorded;
    out.total = std::chrono::duration<double>(Clock::now() - t0).count();
    return out;
  }

  // ---- the search ----
  bool cancelled = false, by_callback = false;
  const planner::PlanResult res = I.search(use, req, cancelled, by_callback);
  I.report(use, req, res, cancelled, by_callback, out);
  out.plan.changes = recorded;
  return out;
}

}  // namespace teamgrasp
