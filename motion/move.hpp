#pragma once
/// \file One robot's move from a start to a goal state, everything else
/// holding still: a straight line when it is free, else OMPL's RRT-Connect in
/// the robot's configuration space (planar base x, y, yaw and the arm joints;
/// the opening holds), then shortcut. Deterministic: the planner stops on an
/// iteration count, never on time, and samples from its own stream seeded by
/// the request alone, so a move gives the same path whatever runs beside it.
#include <cstdint>
#include <string>
#include <vector>

#include "motion/world.hpp"

namespace teamgrasp::motion {

struct MoveRequest {
  int type = 0;
  Config start, goal;
  const Load* load = nullptr;            ///< held throughout (may be null)
  std::vector<Static> statics;           ///< what holds still
  Exemption exemption;
  std::uint64_t seed = 1;                ///< this move's own stream
  int max_iterations = 20000;            ///< RRT-Connect iterations
  int shortcut_tries = 200;              ///< random shortcut attempts after a path is found
  double step = 0.01;                    ///< m: the largest displacement of any point between checked states
};

struct MoveResult {
  bool ok = false;
  std::vector<Config> path;              ///< start ... goal (at least two states) when ok
  int iterations = 0;                    ///< 0: the straight line was free
  double seconds = 0;                    ///< wall time (not deterministic)
  double length = 0;                     ///< sum of World::displacement over the path's segments
  std::string reason;                    ///< when not ok: what blocked it
};

/// Whether every state from a to b, at most `step` apart in World::displacement, is free.
bool segment_free(const World& w, const MoveRequest& r, const Config& a, const Config& b);
/// The state a fraction s of the way from a to b (linear; yaw the short way round).
Config interpolate(const Config& a, const Config& b, double s);

/// Plans the move; never throws for a move that has no path (ok = false and a reason).
MoveResult plan_move(const World& w, const MoveRequest& r);

}  // namespace teamgrasp::motion
