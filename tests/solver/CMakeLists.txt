sandpile_add_test(test_solver
  SOURCES test_binary_collisions.cpp test_dynamics.cpp test_funnel.cpp test_hard_cases.cpp test_flow_monitor.cpp test_gravity_tilt.cpp
          test_plate_source.cpp test_cpu_stages.cpp
  DEPS sandpile_solver
  LABELS solver)

# The hard cases that take many steps (about a minute each at 1 thread;
# docs/hard-cases.md).
sandpile_add_test(test_hard_cases_long
  SOURCES test_hard_cases_long.cpp
  DEPS sandpile_solver
  LABELS hard TIMEOUT 900)

# The full-size column (1,000 grains, 1e6 steps): ~15 min on 2 cores, label `long`, which
# scripts/test.sh leaves out unless given --long.
sandpile_add_test(test_hard_cases_column_long
  SOURCES test_hard_cases_column_long.cpp
  DEPS sandpile_solver
  LABELS long TIMEOUT 28800)

# scene.savings: wall culling and Verlet lists exact, sleeping sets sleep and wake.
sandpile_add_test(test_savings
  SOURCES test_savings.cpp
  DEPS sandpile_solver
  LABELS solver TIMEOUT 300)

# The run loop of `sandpile run`, `sandpile bench` and the GUI: steps, samples, frames, stops.
sandpile_add_test(test_run_loop
  SOURCES test_run_loop.cpp
  DEPS sandpile_solver
  LABELS solver)

# Tangential springs, rolling resistance and per-contact history against exact answers.
sandpile_add_test(test_contact_history
  SOURCES test_contact_history.cpp
  DEPS sandpile_solver
  LABELS solver TIMEOUT 600)

# fill.mode "continuous" on the CPU: rate, layers, no overlap at insertion, seeds, threads, history.
sandpile_add_test(test_continuous_fill
  SOURCES test_continuous_fill.cpp
  DEPS sandpile_solver
  LABELS solver TIMEOUT 600)

# Checkpoint and resume, bit-identical on the CPU.
sandpile_add_test(test_checkpoint
  SOURCES test_checkpoint.cpp
  DEPS sandpile_io
  LABELS solver TIMEOUT 600)

# The batched (SIMD) pair stage is the scalar pair loop, bit for bit.
sandpile_add_test(test_pair_stage
  SOURCES test_pair_stage.cpp
  DEPS sandpile_solver
  LABELS solver TIMEOUT 600)

# The pair stage's chunks cost the same; their spills join in order.
sandpile_add_test(test_pair_chunks
  SOURCES test_pair_chunks.cpp
  DEPS sandpile_solver
  LABELS solver)

# The fused per-grain passes are the stages one by one, bit for bit.
sandpile_add_test(test_fused_passes
  SOURCES test_fused_passes.cpp
  DEPS sandpile_solver
  LABELS solver TIMEOUT 600)

# The batched kick is the scalar kick, bit for bit.
sandpile_add_test(test_kick_stage
  SOURCES test_kick_stage.cpp
  DEPS sandpile_solver
  LABELS solver TIMEOUT 600)

# The instruction-set units hand the linker no shared inline code compiled
# for their instruction set (it would fault on a CPU without it). Checked
# in optimised builds: an unoptimised one (Debug) leaves such helpers out of
# line, and is not portable across CPUs for that reason (README).
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64|amd64" AND CMAKE_BUILD_TYPE MATCHES "^(Release|RelWithDebInfo|MinSizeRel)$")
  add_test(NAME IsaUnits.OnlyTheirOwnKernelsAreWeakSymbols
           COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/check-isa-symbols.sh $<TARGET_FILE:sandpile_solver>)
  set_tests_properties(IsaUnits.OnlyTheirOwnKernelsAreWeakSymbols PROPERTIES LABELS solver)
endif()
