sandpile_add_test(test_cli
  SOURCES test_cli.cpp
  DEPS nlohmann_json::nlohmann_json
  LABELS app)
target_compile_definitions(test_cli PRIVATE SANDPILE_EXE="$<TARGET_FILE:sandpile>")
add_dependencies(test_cli sandpile)

# `sandpile bench` (only in builds with the analysis and plot layers).
if(TARGET sandpile_bench_command)
  sandpile_add_test(test_bench_cli
    SOURCES test_bench_cli.cpp
    DEPS nlohmann_json::nlohmann_json
    LABELS app TIMEOUT 300)
  target_compile_definitions(test_bench_cli PRIVATE SANDPILE_EXE="$<TARGET_FILE:sandpile>")
  add_dependencies(test_bench_cli sandpile)

  # `sandpile bench --peers`, the dense-pile case: a 1,500-sphere pile in every code.
  sandpile_add_test(test_bench_peers_dense
    SOURCES test_bench_peers_dense.cpp
    DEPS nlohmann_json::nlohmann_json
    LABELS app TIMEOUT 600)
  target_compile_definitions(test_bench_peers_dense PRIVATE SANDPILE_EXE="$<TARGET_FILE:sandpile>")
  add_dependencies(test_bench_peers_dense sandpile)

  # `sandpile calibrate`: a small sweep's files, bad options.
  sandpile_add_test(test_calibrate_cli
    SOURCES test_calibrate_cli.cpp
    LABELS app TIMEOUT 300)
  target_compile_definitions(test_calibrate_cli PRIVATE SANDPILE_EXE="$<TARGET_FILE:sandpile>")
  add_dependencies(test_calibrate_cli sandpile)
endif()

# Bad input never crashes `sandpile run`: mutated scenes and runs
# killed with SIGKILL; both check every file of the folders they leave.
if(TARGET sandpile_analysis_io)
  sandpile_add_test(test_run_robustness
    SOURCES test_run_mutations.cpp test_run_kill.cpp
    DEPS sandpile_io sandpile_analysis_io nlohmann_json::nlohmann_json
    LABELS app TIMEOUT 900)
  target_compile_definitions(test_run_robustness PRIVATE SANDPILE_EXE="$<TARGET_FILE:sandpile>"
                             SANDPILE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(test_run_robustness sandpile)
  if(TARGET sandpile-gui)
    target_compile_definitions(test_run_robustness PRIVATE SANDPILE_GUI_EXE="$<TARGET_FILE:sandpile-gui>")
    add_dependencies(test_run_robustness sandpile-gui)
  endif()
endif()

# `sandpile run` with fill.mode "continuous": run.json's insertion record, bad rates, GPU refusal.
sandpile_add_test(test_cli_continuous
  SOURCES test_cli_continuous.cpp
  DEPS nlohmann_json::nlohmann_json
  LABELS app)
target_compile_definitions(test_cli_continuous PRIVATE SANDPILE_EXE="$<TARGET_FILE:sandpile>")
add_dependencies(test_cli_continuous sandpile)

# `sandpile run --resume`: killed and resumed runs equal the uninterrupted one, byte for byte.
sandpile_add_test(test_run_resume
  SOURCES test_run_resume.cpp
  DEPS nlohmann_json::nlohmann_json
  LABELS app TIMEOUT 600)
target_compile_definitions(test_run_resume PRIVATE SANDPILE_EXE="$<TARGET_FILE:sandpile>" SANDPILE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(test_run_resume sandpile)
