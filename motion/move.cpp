// One robot's move: the straight line, or OMPL's RRT-Connect with the
// project's collision model (motion/world.hpp), then random shortcuts, all
// from the request's own random stream. OMPL stays inside this file.
#include "motion/move.hpp"

#include <ompl/base/MotionValidator.h>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/ScopedState.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/StateSampler.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/base/spaces/SE2StateSpace.h>
#include <ompl/datastructures/NearestNeighborsLinear.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/util/Console.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <random>

namespace teamgrasp::motion {

namespace ob = ompl::base;
namespace og = ompl::geometric;

Config interpolate(const Config& a, const Config& b, double s) {
  Config c;
  c.x = a.x + s * (b.x - a.x);
  c.y = a.y + s * (b.y - a.y);
  c.yaw = a.yaw + s * std::remainder(b.yaw - a.yaw, 2 * M_PI);
  c.q.resize(a.q.size());
  for (std::size_t k = 0; k < a.q.size(); ++k) c.q[k] = a.q[k] + s * (b.q[k] - a.q[k]);
  c.opening = a.opening + s * (b.opening - a.opening);
  return c;
}

namespace {

// States checked strictly after a, up to and including b; the fraction of the
// last free one in `last` (0 when the first step already collides), and what
// blocks the first state that is not free in `why`.
bool walk(const World& w, const MoveRequest& r, const Config& a, const Config& b, double* last, std::string* why = nullptr) {
  const double d = w.displacement(r.type, a, b, r.load);
  const int n = std::max(1, static_cast<int>(std::ceil(d / r.step)));
  for (int k = 1; k <= n; ++k) {
    const double s = static_cast<double>(k) / n;
    if (!w.free(r.type, interpolate(a, b, s), r.load, r.statics, r.exemption, why)) {
      if (last) *last = static_cast<double>(k - 1) / n;
      return false;
    }
  }
  if (last) *last = 1;
  return true;
}

}  // namespace

bool segment_free(const World& w, const MoveRequest& r, const Config& a, const Config& b) { return walk(w, r, a, b, nullptr); }

namespace {

// The configuration space: SE(2) for the base (bounded by the world's xy box)
// and the arm joints within their limits; the opening is the request's start.
class Space {
 public:
  Space(const World& w, const MoveRequest& r) : w_(w), r_(r) {
    const auto& m = w.problem().types[r.type].model;
    auto se2 = std::make_shared<ob::SE2StateSpace>();
    ob::RealVectorBounds b2(2);
    b2.setLow(0, w.lo().x());
    b2.setHigh(0, w.hi().x());
    b2.setLow(1, w.lo().y());
    b2.setHigh(1, w.hi().y());
    se2->setBounds(b2);
    const int dof = m.dof();
    auto arm = std::make_shared<ob::RealVectorStateSpace>(dof);
    ob::RealVectorBounds bq(dof);
    for (int k = 0; k < dof; ++k) {
      bq.setLow(k, m.joints[m.arm_joints[k]].lower);
      bq.setHigh(k, m.joints[m.arm_joints[k]].upper);
    }
    arm->setBounds(bq);
    auto compound = std::make_shared<ob::CompoundStateSpace>();
    compound->addSubspace(se2, 1.0);
    compound->addSubspace(arm, 1.0);
    space_ = compound;
  }
  const ob::StateSpacePtr& space() const { return space_; }

  void to_state(const Config& c, ob::State* s) const {
    auto* cs = s->as<ob::CompoundState>();
    auto* b = cs->as<ob::SE2StateSpace::StateType>(0);
    b->setXY(c.x, c.y);
    b->setYaw(std::remainder(c.yaw, 2 * M_PI));
    auto* q = cs->as<ob::RealVectorStateSpace::StateType>(1);
    for (std::size_t k = 0; k < c.q.size(); ++k) q->values[k] = c.q[k];
  }
  Config from_state(const ob::State* s) const {
    const auto* cs = s->as<ob::CompoundState>();
    const auto* b = cs->as<ob::SE2StateSpace::StateType>(0);
    const auto* q = cs->as<ob::RealVectorStateSpace::StateType>(1);
    Config c;
    c.x = b->getX();
    c.y = b->getY();
    c.yaw = b->getYaw();
    c.q.assign(q->values, q->values + r_.start.q.size());
    c.opening = r_.start.opening;
    return c;
  }

 private:
  const World& w_;
  const MoveRequest& r_;
  ob::StateSpacePtr space_;
};

// Uniform samples from the request's own stream (OMPL's RNG is process-wide
// and seeded in the order its instances are made; this one is not).
class Sampler : public ob::StateSampler {
 public:
  Sampler(const ob::StateSpace* s, const World& w, const MoveRequest& r) : ob::StateSampler(s), w_(w), r_(r), rng_(r.seed) {}
  void sampleUniform(ob::State* s) override {
    const auto& m = w_.problem().types[r_.type].model;
    auto* cs = s->as<ob::CompoundState>();
    auto* b = cs->as<ob::SE2StateSpace::StateType>(0);
    b->setXY(u(w_.lo().x(), w_.hi().x()), u(w_.lo().y(), w_.hi().y()));
    b->setYaw(u(-M_PI, M_PI));
    auto* q = cs->as<ob::RealVectorStateSpace::StateType>(1);
    for (int k = 0; k < m.dof(); ++k) q->values[k] = u(m.joints[m.arm_joints[k]].lower, m.joints[m.arm_joints[k]].upper);
  }
  void sampleUniformNear(ob::State* s, const ob::State* near, double distance) override {
    sampleUniform(s);
    space_->interpolate(near, s, std::min(1.0, distance / std::max(space_->distance(near, s), 1e-12)), s);
  }
  void sampleGaussian(ob::State* s, const ob::State* mean, double stdDev) override { sampleUniformNear(s, mean, stdDev); }

 private:
  double u(double lo, double hi) { return lo + (hi - lo) * std::uniform_real_distribution<double>(0, 1)(rng_); }
  const World& w_;
  const MoveRequest& r_;
  std::mt19937_64 rng_;
};

// OMPL's motion checks are the stage's own (walk), so that the planner and
// the shortcuts agree on what a free segment is.
class Validator : public ob::MotionValidator {
 public:
  Validator(ob::SpaceInformation* si, const World& w, const MoveRequest& r, const Space& sp)
      : ob::MotionValidator(si), w_(w), r_(r), sp_(sp) {}
  bool checkMotion(const ob::State* s1, const ob::State* s2) const override {
    return walk(w_, r_, sp_.from_state(s1), sp_.from_state(s2), nullptr);
  }
  bool checkMotion(const ob::State* s1, const ob::State* s2, std::pair<ob::State*, double>& last) const override {
    double f = 0;
    const bool ok = walk(w_, r_, sp_.from_state(s1), sp_.from_state(s2), &f);
    if (!ok) {
      if (last.first) sp_.to_state(interpolate(sp_.from_state(s1), sp_.from_state(s2), f), last.first);
      last.second = f;
    }
    return ok;
  }

 private:
  const World& w_;
  const MoveRequest& r_;
  const Space& sp_;
};

// OMPL's informational lines would fill the terminal: warnings and errors only.
void quiet_ompl() {
  static std::once_flag once;
  std::call_once(once, [] { ompl::msg::setLogLevel(ompl::msg::LOG_WARN); });
}

// RRT-Connect from start to goal under the iteration budget; the path's states, or empty.
std::vector<Config> rrt_connect(const World& w, const MoveRequest& r, int& iterations) {
  quiet_ompl();
  const Space sp(w, r);
  sp.space()->setStateSamplerAllocator(
      [&w, &r](const ob::StateSpace* s) -> ob::StateSamplerPtr { return std::make_shared<Sampler>(s, w, r); });
  auto si = std::make_shared<ob::SpaceInformation>(sp.space());
  si->setStateValidityChecker(
      [&](const ob::State* s) { return w.free(r.type, sp.from_state(s), r.load, r.statics, r.exemption, nullptr); });
  si->setMotionValidator(std::make_shared<Validator>(si.get(), w, r, sp));
  si->setup();
  ob::ScopedState<> start(sp.space()), goal(sp.space());
  sp.to_state(r.start, start.get());
  sp.to_state(r.goal, goal.get());
  auto pdef = std::make_shared<ob::ProblemDefinition>(si);
  pdef->setStartAndGoalStates(start, goal);
  auto planner = std::make_shared<og::RRTConnect>(si);
  planner->setNearestNeighbors<ompl::NearestNeighborsLinear>();  // GNAT's pivots come from OMPL's process-wide RNG
  planner->setRange(0.5);
  planner->setProblemDefinition(pdef);
  iterations = 0;
  const ob::PlannerTerminationCondition ptc([&] { return ++iterations > r.max_iterations; });
  const ob::PlannerStatus status = planner->solve(ptc);
  iterations = std::min(iterations, r.max_iterations);
  std::vector<Config> out;
  if (status != ob::PlannerStatus::EXACT_SOLUTION) return out;
  auto* path = pdef->getSolutionPath()->as<og::PathGeometric>();
  for (const ob::State* s : path->getStates()) out.push_back(sp.from_state(s));
  out.front() = r.start;  // the exact end states (OMPL's yaw is wrapped into [-pi, pi])
  out.back() = r.goal;
  return out;
}

// Random shortcuts from the request's stream: a pair of states whose straight
// segment is free replaces what lies between them.
void shortcut(const World& w, const MoveRequest& r, std::vector<Config>& path) {
  std::mt19937_64 rng(r.seed ^ 0x9e3779b97f4a7c15ull);
  for (int t = 0; t < r.shortcut_tries && path.size() > 2; ++t) {
    std::uniform_int_distribution<std::size_t> pick(0, path.size() - 1);
    std::size_t i = pick(rng), j = pick(rng);
    if (i > j) std::swap(i, j);
    if (j < i + 2) continue;
    if (segment_free(w, r, path[i], path[j])) path.erase(path.begin() + static_cast<std::ptrdiff_t>(i) + 1, path.begin() + static_cast<std::ptrdiff_t>(j));
  }
}

}  // namespace

MoveResult plan_move(const World& w, const MoveRequest& r) {
  const auto t0 = std::chrono::steady_clock::now();
  MoveResult out;
  auto done = [&] {
    out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    for (std::size_t k = 1; k < out.path.size(); ++k) out.length += w.displacement(r.type, out.path[k - 1], out.path[k], r.load);
    return out;
  };
  std::string why;
  if (!w.free(r.type, r.start, r.load, r.statics, r.exemption, &why)) {
    out.reason = "its start is blocked: " + why;
    return done();
  }
  if (!w.free(r.type, r.goal, r.load, r.statics, r.exemption, &why)) {
    out.reason = "its goal is blocked: " + why;
    return done();
  }
  double at = 0;
  if (walk(w, r, r.start, r.goal, &at, &why)) {
    out.ok = true;
    out.path = {r.start, r.goal};
    return done();
  }
  out.path = rrt_connect(w, r, out.iterations);
  if (out.path.empty()) {
    char frac[32];
    std::snprintf(frac, sizeof frac, "%.0f %%", 100 * at);
    out.reason = "no path within " + std::to_string(r.max_iterations) + " RRT-Connect iterations (the straight move stops at " +
                 frac + " of the way: " + why + ")";
    return done();
  }
  shortcut(w, r, out.path);
  out.ok = true;
  return done();
}

}  // namespace teamgrasp::motion
