#pragma once
/// \file The offline stage on MPI ranks (teamgrasp-precompute-mpi): the same
/// cache, byte for byte, as precompute_database in one process.
///
/// The partition is static and deterministic: variable v's values on rank
/// v mod K, the regrasp graph of transfer t on rank t mod K, the pair tables
/// of operation o on rank o mod K. Every rank runs the (cheap) grasp stage
/// itself and checks that it read the same inputs as rank 0. The values and
/// the graphs are then exchanged among all ranks (every rank needs every
/// value to build its tables); the tables go to rank 0 one operation at a
/// time, in operation order, and rank 0 streams them into the cache file, so
/// that no rank holds more than one operation's tables. Each rank uses TBB on
/// the cores it is given.
///
/// Only this library and teamgrasp-precompute-mpi link MPI.
#include <mpi.h>

#include <stdexcept>
#include <string>

#include "precompute/database.hpp"

namespace teamgrasp::precompute {

/// A rank failed: its number, its error and the exit code its error maps to
/// (1: no solution, 2: bad input, 3: internal).
class RankError : public std::runtime_error {
 public:
  RankError(int rank, int code, const std::string& what)
      : std::runtime_error("rank " + std::to_string(rank) + ": " + what), rank_(rank), code_(code) {}
  int rank() const { return rank_; }
  int code() const { return code_; }
  /// Whether every rank knows of the failure (it was exchanged collectively),
  /// so that all can stop; otherwise the caller must abort the job.
  bool collective = false;

 private:
  int rank_, code_;
};

/// Runs on every rank of `comm`; rank 0 writes `path` (through a temporary
/// file and a rename) and gets the full report, the other ranks a report of
/// their own share. Throws RankError on every rank that learns of a failure.
DatabaseReport precompute_distributed(const formats::Problem& pb, const DatabaseOptions& opt, const std::string& path,
                                      MPI_Comm comm);

}  // namespace teamgrasp::precompute
