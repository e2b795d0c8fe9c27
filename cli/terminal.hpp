#pragma once
/// \file Internal: what the subcommands ask of the terminal (header-only, so
/// that the lean `teamgrasp plan` front needs nothing of cli/common.cpp).
#include <unistd.h>

namespace teamgrasp::cli {

/// Whether stderr is a terminal (progress displays only then).
inline bool stderr_is_tty() { return ::isatty(STDERR_FILENO) == 1; }

}  // namespace teamgrasp::cli
