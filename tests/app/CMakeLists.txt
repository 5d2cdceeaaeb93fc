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
endif()

# Issue 12: `sandpile run` with fill.mode "continuous": run.json's insertion record, bad rates, GPU refusal.
sandpile_add_test(test_cli_continuous
  SOURCES test_cli_continuous.cpp
  DEPS nlohmann_json::nlohmann_json
  LABELS app)
target_compile_definitions(test_cli_continuous PRIVATE SANDPILE_EXE="$<TARGET_FILE:sandpile>")
add_dependencies(test_cli_continuous sandpile)
