sandpile_add_test(test_solver
  SOURCES test_binary_collisions.cpp test_dynamics.cpp test_funnel.cpp test_hard_cases.cpp
  DEPS sandpile_solver
  LABELS solver)
