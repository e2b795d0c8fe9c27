// bench_ik: `teamgrasp-bench ik` in an executable of its own, which loads no
// OMPL. Debian's libompl.so.16 and liborocos-kdl.so.1.5 both export
// Eigen::JacobiSVD<MatrixXd, 2>::allocate, built against Eigen headers whose
// JacobiSVD layouts differ (its flags at offset 0x41 in one, 0x45 in the
// other); in a process that loads OMPL first, KDL's ChainIkSolverPos_LMA
// calls OMPL's copy on its own object and fails Eigen's "didn't compute U"
// assertion. teamgrasp-bench links the motion stage (OMPL), so its `ik`
// subcommand runs this program with the same options.
#include <CLI/CLI.hpp>
#include <filesystem>
#include <iostream>

#include "bench.hpp"

int main(int argc, char** argv) {
  using namespace teamgrasp::bench;
  CLI::App app{"bench_ik: TRAC-IK's protocol (ours against KDL NR_JL, 5 ms per pose) and the LMA extras "
               "(teamgrasp-bench ik runs this program)"};
  BlockArgs a;
  std::string out = "bench-out";
  app.add_option("--out", out, "folder for ik.json")->capture_default_str();
  app.add_flag("--protocol-only", a.protocol_only, "only TRAC-IK's protocol, not the LMA extras");
  app.add_option("--repetitions", a.repetitions, "repetitions of the LMA extras")->check(CLI::Range(1, 1000))->capture_default_str();
  app.add_option("--seed", a.seed, "random seed of the poses")->capture_default_str();
  app.add_option("--poses", a.ik_poses, "targets per model (TRAC-IK's protocol: 10,000)")
      ->check(CLI::Range(1, 1000000))->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  try {
    std::filesystem::create_directories(out);
    a.out = out;
    return run_ik(a);
  } catch (const std::exception& e) {
    std::cerr << "bench_ik: error: " << e.what() << "\n";
    return 3;
  }
}
