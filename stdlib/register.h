// Registers every native of the standard library into a registry (called by the CLI).
#pragma once

#include "runtime/native_registry.h"

namespace hcc::stdlib {

struct StdlibOptions {
  /// False refuses natives that read files (DemTerrain), with a run error: for callers
  /// whose model text is untrusted and must not reach the disk (the fuzzer).
  bool allow_files = true;
};

void register_all(runtime::NativeRegistry& registry, const StdlibOptions& options = {});

}  // namespace hcc::stdlib
