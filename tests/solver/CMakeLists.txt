sandpile_add_test(test_solver
  SOURCES test_binary_collisions.cpp
  DEPS sandpile_solver
  LABELS solver)
