#include "precompute/chair_cache.hpp"

#include <gtest/gtest.h>

#include "testutil.hpp"

namespace teamgrasp::test {

const std::string& coarse_chair_cache() {
  static const std::string path = [] {
    const std::string dir = make_temp_dir("cache");
    const std::string p = dir + "/chair.tgc";
    const auto r = run_cli("precompute " + source_path("examples/chair/problem.json") + " -o " + p +
                           " --resolution coarse --threads 2 --seed 1");
    if (r.exit_code != 0) ADD_FAILURE() << r.output;
    return p;
  }();
  return path;
}

const std::string& coarse_chair_mixed_cache() {
  static const std::string path = [] {
    const std::string dir = make_temp_dir("cache");
    const std::string p = dir + "/chair_mixed.tgc";
    const auto r = run_cli("precompute " + source_path("examples/chair_mixed/problem.json") + " -o " + p +
                           " --resolution coarse --threads 2 --seed 1");
    if (r.exit_code != 0) ADD_FAILURE() << r.output;
    return p;
  }();
  return path;
}

}  // namespace teamgrasp::test
