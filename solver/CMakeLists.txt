find_package(Eigen3 3.3 REQUIRED NO_MODULE)
sandpile_add_library(sandpile_solver
  SOURCES clump.cpp contact_model.cpp fill.cpp resolve_model.cpp cpu_solver.cpp flow_monitor.cpp run_loop.cpp
  DEPS Eigen3::Eigen OpenMP::OpenMP_CXX)
