// Links teamgrasp_planner alone; check_isolation.cmake inspects its libraries.
#include <cstdio>

#include "planner/bitset.hpp"

int main() {
  teamgrasp::planner::Bitset b(130, true);
  std::printf("%zu\n", b.count());
  return b.count() == 130 ? 0 : 1;
}
