// The exit codes of `hcc` (BSD sysexits, as docs/cli.md lists them).
#pragma once

namespace hcc::cli {

inline constexpr int kExitOk = 0;
inline constexpr int kExitUsage = 64;       // EX_USAGE: bad command line, missing input file
inline constexpr int kExitModelError = 65;  // EX_DATAERR: syntax or check error in a model
inline constexpr int kExitNoInput = 66;     // EX_NOINPUT: hcc plot: a CSV or DEM cannot be read
inline constexpr int kExitRunFailure = 70;  // EX_SOFTWARE: solver failure, Zeno, run error
inline constexpr int kExitCantCreate = 73;  // EX_CANTCREAT: hcc plot: an image cannot be written
inline constexpr int kExitIoError = 74;     // EX_IOERR: hcc run: an output write failed
/// A run stopped by a signal exits 128 + the signal's number, as a shell reports a process
/// killed by it (SIGHUP 129, SIGINT 130, SIGTERM 143).
inline constexpr int kExitSignalBase = 128;

}  // namespace hcc::cli
