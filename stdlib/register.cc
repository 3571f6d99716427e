#include "stdlib/register.h"

#include "stdlib/math_functions.h"

namespace hcc::stdlib {

void register_all(runtime::NativeRegistry& registry) { register_math_functions(registry); }

}  // namespace hcc::stdlib
