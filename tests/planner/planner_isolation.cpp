// Links teamgrasp_planner alone (with the cache reader it depends on) and
// plans a small CSP; check_isolation.cmake inspects the libraries it needs.
#include <cstdio>

#include "planner/csp.hpp"
#include "planner/solver.hpp"

int main() {
  using namespace teamgrasp::planner;
  Csp::Spec spec;
  spec.ops.resize(2);
  spec.ops[0].grasps = {{0, 1}, {2, 3}};
  spec.ops[0].producer = {-1, -1};
  spec.ops[1].grasps = {{1, 2}, {5}};
  spec.ops[1].producer = {0, -1};
  spec.compatible = [](int, int, std::uint32_t i, int, std::uint32_t j) { return i != j; };
  const Csp csp = Csp::from_spec(spec);
  const auto r = plan(csp, "portfolio", PlanOptions{});
  std::printf("%s %d\n", to_string(r.status), r.plan.regrasps);
  return r.status == PlanStatus::Optimal && r.plan.regrasps == 0 ? 0 : 1;
}
