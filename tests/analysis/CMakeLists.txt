# Tests of the analysis layer: synthetic signals with known answers,
# bad input, and `sandpile analyze` end to end on a synthetic run folder.
sandpile_add_test(test_analysis_algorithms
  SOURCES test_energy_series.cpp test_spectrum.cpp test_power_law.cpp test_collapse.cpp
          test_angle_of_repose.cpp test_avalanches.cpp test_avalanche_definition.cpp test_flank_check.cpp
          test_rim_events.cpp
  DEPS sandpile_analysis
  LABELS analysis TIMEOUT 120)

sandpile_add_test(test_analysis_command
  SOURCES test_analyze_command.cpp test_plot.cpp test_run_folder.cpp test_tilt_hysteresis.cpp
  DEPS sandpile_analyze_command sandpile_analysis_io sandpile_plot nlohmann_json::nlohmann_json
  LABELS analysis TIMEOUT 120)

# The flank check on a small real run (`sandpile run` pours a
# pile; `sandpile analyze` compares its frames with the detected avalanches).
if(TARGET sandpile)
  sandpile_add_test(test_flank_check_run
    SOURCES test_flank_check_run.cpp
    DEPS sandpile_analyze_command sandpile_analysis_io nlohmann_json::nlohmann_json
    LABELS analysis TIMEOUT 600)
  target_compile_definitions(test_flank_check_run PRIVATE SANDPILE_EXE="$<TARGET_FILE:sandpile>")
  add_dependencies(test_flank_check_run sandpile)
endif()
