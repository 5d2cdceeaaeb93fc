find_package(Eigen3 3.3 REQUIRED NO_MODULE)
sandpile_add_library(sandpile_solver
  SOURCES clump.cpp contact_model.cpp fill.cpp insertion.cpp resolve_model.cpp cpu_solver.cpp flow_monitor.cpp contact_law_check.cpp run_loop.cpp
  DEPS Eigen3::Eigen OpenMP::OpenMP_CXX)
# The shared contact law must not convert floating-point values implicitly
# (a missing built-in would bind to C's int abs(int)): contact_law_check.cpp
# instantiates all of it with the warning made an error.
set_source_files_properties(contact_law_check.cpp PROPERTIES COMPILE_OPTIONS "-Wfloat-conversion;-Wconversion;-Werror=float-conversion;-Werror=conversion")
# The force loops never read errno: without it sqrt is one instruction, not
# a call guarded by a negative-argument check (results are unchanged).
set_source_files_properties(cpu_solver.cpp PROPERTIES COMPILE_OPTIONS "-fno-math-errno")
