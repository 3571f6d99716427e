// The exit codes of `hcc` (BSD sysexits, as docs/cli.md lists them).
#pragma once

namespace hcc::cli {

inline constexpr int kExitOk = 0;
inline constexpr int kExitUsage = 64;       // EX_USAGE: bad command line, missing input file
inline constexpr int kExitModelError = 65;  // EX_DATAERR: syntax or check error in a model
inline constexpr int kExitRunFailure = 70;  // EX_SOFTWARE: solver failure, Zeno, run error

}  // namespace hcc::cli
