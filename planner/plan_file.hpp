#pragma once
/// \file The plan file of a planner result: robot identities (from
/// assign_robots), each input's configuration read from the cache's value
/// arrays, the transfers, what every carrying robot does in between, and the
/// set-down sequence of every regrasp from the regrasp graphs.
///
/// A separate library (teamgrasp_plan_output) from the planner itself, which
/// links the cache reader alone; this one also needs formats' plan writer.
#include <cstdint>
#include <string>

#include "formats/cache.hpp"
#include "formats/plan.hpp"
#include "planner/csp.hpp"
#include "planner/search.hpp"

namespace teamgrasp::planner {

/// Builds the plan file. Returns false with `error` when the plan cannot be
/// given robots (never for a plan that check_plan accepts); throws
/// formats::CacheError when the cache's arrays do not hold together.
bool make_plan_file(const formats::CacheView& view, const Csp& csp, const PlanResult& res, const std::string& algorithm,
                    std::uint64_t seed, formats::PlanFile& out, std::string& error);
/// The same, making the view of the reader first.
bool make_plan_file(const formats::CacheReader& r, const Csp& csp, const PlanResult& res, const std::string& algorithm,
                    std::uint64_t seed, formats::PlanFile& out, std::string& error);

}  // namespace teamgrasp::planner
