#pragma once
/// \file Internal: how both executables turn a subcommand's exceptions into
/// exit codes (README.md): bad input 2 (out of memory included), internal
/// error 3.
#include <functional>
#include <new>
#include <iostream>

#include "cli/commands.hpp"
#include "formats/cache.hpp"
#include "formats/error.hpp"

namespace teamgrasp::cli {

inline int run_guarded(const std::function<int()>& run) {
  try {
    return run();
  } catch (const formats::InputError& e) {
    std::cerr << "teamgrasp: error: " << e.what() << "\n";
    return kBadInput;
  } catch (const formats::CacheError& e) {
    std::cerr << "teamgrasp: error: " << e.what() << "\n";
    return kBadInput;
  } catch (const std::bad_alloc&) {
    // The input asks for more memory than there is (or than ulimit -v
    // gives): an input error, said as such. `check` prints the estimate.
    std::cerr << "teamgrasp: error: out of memory: the input needs more memory than this process may take; `teamgrasp "
                 "check PROBLEM` estimates a problem's memory (precompute refuses beyond --max-memory), and coarser "
                 "/sampling steps or --resolution coarse need less\n";
    return kBadInput;
  } catch (const std::exception& e) {
    std::cerr << "teamgrasp: internal error: " << e.what() << "\n";
    return kInternal;
  }
}

}  // namespace teamgrasp::cli
