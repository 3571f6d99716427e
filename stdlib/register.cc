#include "stdlib/register.h"

#include "stdlib/math_functions.h"
#include "stdlib/terrain_natives.h"

namespace hcc::stdlib {

void register_all(runtime::NativeRegistry& registry, const StdlibOptions& options) {
  register_math_functions(registry);
  register_terrain_classes(registry, options.allow_files);
}

}  // namespace hcc::stdlib
