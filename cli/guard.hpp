#pragma once
/// \file Internal: how both executables turn a subcommand's exceptions into
/// exit codes (DESIGN.md): bad input 2, internal error 3.
#include <functional>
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
  } catch (const std::exception& e) {
    std::cerr << "teamgrasp: internal error: " << e.what() << "\n";
    return kInternal;
  }
}

}  // namespace teamgrasp::cli
