#pragma once
// A coarse chair cache made once per test program with the real command.
#include <string>

namespace teamgrasp::test {

/// Path of a coarse chair cache (seed 1, 2 threads), made on first use.
const std::string& coarse_chair_cache();
/// Path of a coarse cache of examples/chair_mixed (two robot types; seed 1, 2 threads), made on first use.
const std::string& coarse_chair_mixed_cache();

}  // namespace teamgrasp::test
