#include "stdlib/register.h"

#include "stdlib/math_functions.h"
#include "stdlib/terrain_natives.h"
#include "stdlib/terramechanics.h"

namespace hcc::stdlib {

void register_all(runtime::NativeRegistry& registry, const StdlibOptions& options) {
  register_math_functions(registry);
  register_terrain_classes(registry, options.allow_files);
  register_terramechanics(registry);
}

}  // namespace hcc::stdlib
