# hcc_solver: numerical core. Knows nothing of syntax (no dependency on lang).
# Public headers expose only the standard library (and fmt via StructureResult messages);
# Eigen, Boost.Graph and SUNDIALS stay private implementation details.
add_library(hcc_solver STATIC
  expr.cc
  derivative.cc
  tape.cc
  structure.cc
  newton.cc
  point_solver.cc
  ida_solver.cc
  index_check.cc
  higher_derivatives.cc
  pantelides.cc
  index_reduction.cc
  switches.cc
  initialization.cc
)
target_include_directories(hcc_solver PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(hcc_solver
  PUBLIC fmt::fmt
  PRIVATE
    Eigen3::Eigen
    Boost::headers
    SUNDIALS::ida_shared
    SUNDIALS::nvecserial_shared
    SUNDIALS::sunmatrixdense_shared
    SUNDIALS::sunmatrixsparse_shared
    SUNDIALS::sunlinsoldense_shared
    SUNDIALS::sunlinsolklu_shared)
hcc_warnings(hcc_solver)
# The tape's fused instructions (a * b + c, ...) round the product first, as the expression
# graph does: no contraction into fused multiply-adds, whatever the target (solver/tape.h).
set_source_files_properties(tape.cc PROPERTIES COMPILE_OPTIONS -ffp-contract=off)

# The project's serial N_Vector (fast_vector.h): the NVECTOR_SERIAL operations compiled with
# the project's flags (Debian's package is built without optimisation; docs/dependencies.md).
# Its own library so that the hand-written IDA baselines in bench/ can use it without the
# rest of the solver. Needs only SUNDIALS' generic N_Vector functions (N_VNewEmpty, ...).
add_library(hcc_fast_vector STATIC fast_vector.cc)
target_include_directories(hcc_fast_vector PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(hcc_fast_vector PUBLIC SUNDIALS::generic_shared)
hcc_warnings(hcc_fast_vector)
target_link_libraries(hcc_solver PRIVATE hcc_fast_vector)
