// Small native math helpers for models, registered with value and exact gradient:
// clamp(x, lo, hi), deg2rad(x), rad2deg(x), wrap_angle(x) (to [-pi, pi)).
// The elementary functions (sin, sqrt, min, div, ...) are builtins of the language itself
// (lang/builtins.h); these natives bind their arguments by the same rule (lang/arguments.h).
#pragma once

#include "runtime/native_registry.h"

namespace hcc::stdlib {

void register_math_functions(runtime::NativeRegistry& registry);

}  // namespace hcc::stdlib
