// Registers every native of the standard library into a registry (called by the CLI).
#pragma once

#include "runtime/native_registry.h"

namespace hcc::stdlib {

void register_all(runtime::NativeRegistry& registry);

}  // namespace hcc::stdlib
