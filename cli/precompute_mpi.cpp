// teamgrasp-precompute-mpi: `mpirun -n K teamgrasp-precompute-mpi PROBLEM.json -o CACHE.tgc`,
// the offline stage on MPI ranks (precompute/distributed.hpp). The cache is
// byte-identical to `teamgrasp precompute` with the same options. Rank 0
// writes the cache and prints the report; a failing rank fails the whole run
// with its rank's error and no cache is left under the output name.
#include <CLI/CLI.hpp>
#include <mpi.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstring>
#include <iostream>
#include <optional>
#include <vector>

#include "cli/commands.hpp"
#include "cli/guard.hpp"
#include "cli/precompute_cli.hpp"
#include "formats/error.hpp"
#include "formats/temporaries.hpp"
#include "precompute/distributed.hpp"

namespace {

// Rank 0's temporary file, removed when mpirun stops the job with a signal
// (as it does when another rank dies).
char g_temporary[4096];
extern "C" void on_signal(int sig) {
  if (g_temporary[0]) ::unlink(g_temporary);
  ::_exit(128 + sig);
}

}  // namespace

namespace {

using namespace teamgrasp;
using namespace teamgrasp::cli;

// What went wrong on this rank (code kOk: nothing), for the others to learn of.
struct RankOutcome {
  int code = kOk;
  std::string error;
};

// The worst code of every rank; this rank's own error printed when it has one.
int worst_of_ranks(const RankOutcome& mine, int rank) {
  int worst = mine.code;
  MPI_Allreduce(&mine.code, &worst, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
  if (worst != kOk && mine.code != kOk) std::cerr << "teamgrasp-precompute-mpi: rank " << rank << ": error: " << mine.error << "\n";
  return worst;
}

// Loading can fail on one rank alone (a file missing on its node): every
// rank learns of it before any waits for another.
RankOutcome load_on_rank(const PrecomputeArgs& a, std::optional<formats::Problem>& loaded) {
  try {
    loaded.emplace(load_for_precompute(a));
  } catch (const formats::InputError& e) {
    return {kBadInput, e.what()};
  } catch (const formats::CacheError& e) {
    return {kBadInput, e.what()};
  } catch (const std::exception& e) {
    return {kInternal, std::string("internal error: ") + e.what()};
  }
  return {};
}

// The estimate against each rank's memory: a rank on a smaller node refuses
// for all, and every rank learns of it before any waits.
RankOutcome estimate_on_rank(const PrecomputeArgs& a, const formats::Problem& pb, const precompute::DatabaseOptions& opt,
                             int rank) {
  PrecomputeArgs quiet_args = a;
  quiet_args.quiet = a.quiet || rank != 0;
  try {
    check_estimate(quiet_args, pb, opt);
  } catch (const formats::InputError& e) {
    return {kBadInput, e.what()};
  } catch (const std::bad_alloc&) {
    return {kBadInput, "out of memory while estimating the precompute"};
  } catch (const std::exception& e) {
    return {kInternal, std::string("internal error: ") + e.what()};
  }
  return {};
}

void print_rank_peaks(const std::vector<long>& peaks) {
  long sum = 0;
  std::cout << "ranks      peak resident per rank:";
  for (std::size_t r = 0; r < peaks.size(); ++r) {
    std::cout << (r ? ", " : " ") << r << ": " << peaks[r] << " MB";
    sum += peaks[r];
  }
  std::cout << " (" << sum << " MB together)\n";
}

// The distributed precompute, its report on rank 0; `collective_failure` is
// set false for a failure that other ranks may not know of.
int run_ranks(const PrecomputeArgs& a, int rank, int size, bool& collective_failure) {
  std::optional<formats::Problem> loaded;
  if (const int worst = worst_of_ranks(load_on_rank(a, loaded), rank); worst != kOk) return worst;
  const formats::Problem& pb = *loaded;
  const std::string why = team_problem(pb);
  if (!why.empty()) {
    if (rank == 0) std::cerr << why << "\n";
    return kNoSolution;
  }
  auto opt = database_options(a);
  if (const int worst = worst_of_ranks(estimate_on_rank(a, pb, opt, rank), rank); worst != kOk) return worst;
  PrecomputeProgress progress(a, opt, rank == 0);
  if (rank == 0) {
    const std::string tmp = formats::TemporaryFile::name_for(a.output);  // the cache writer's
    std::strncpy(g_temporary, tmp.c_str(), sizeof g_temporary - 1);
    for (const int sig : {SIGTERM, SIGINT, SIGHUP}) std::signal(sig, on_signal);
  }
  const auto t0 = std::chrono::steady_clock::now();
  try {
    const auto rep = precompute::precompute_distributed(pb, opt, a.output, MPI_COMM_WORLD);
    progress.clear();
    const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    long mine = peak_resident_mb();
    std::vector<long> peaks(size);
    MPI_Gather(&mine, 1, MPI_LONG, peaks.data(), 1, MPI_LONG, 0, MPI_COMM_WORLD);
    if (rank == 0) {
      print_precompute_report(pb, a, rep, total, "precompute on " + std::to_string(size) + " MPI ranks");
      print_rank_peaks(peaks);
    }
    return kOk;
  } catch (const precompute::RankError& e) {
    progress.clear();
    collective_failure = e.collective;
    if (rank == 0 || !e.collective) std::cerr << "teamgrasp-precompute-mpi: " << e.what() << "\n";
    return e.code();
  } catch (...) {
    collective_failure = false;  // a fault of this rank alone, after the ranks parted
    throw;
  }
}

}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  CLI::App app{"teamgrasp-precompute-mpi: the offline stage of teamgrasp on MPI ranks "
               "(mpirun -n K teamgrasp-precompute-mpi PROBLEM.json -o CACHE.tgc); the cache is byte-identical to "
               "teamgrasp precompute's"};
  PrecomputeArgs a;
  add_precompute_options(app, a);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = rank == 0 ? app.exit(e) : (e.get_exit_code() == 0 ? 0 : 1);
    MPI_Finalize();
    return rc == 0 ? 0 : kBadInput;
  }
  bool collective_failure = true;  // set false for a failure that other ranks may not know of
  const int code = run_guarded([&]() -> int { return run_ranks(a, rank, size, collective_failure); });
  g_temporary[0] = '\0';
  if (code != kOk && !collective_failure) {
    // Other ranks may wait for this one: stop the job (rank 0's temporary file is gone already).
    MPI_Abort(MPI_COMM_WORLD, code);
  }
  MPI_Finalize();
  return code;
}
