# Tests of the analysis layer (issue 4): synthetic signals with known answers,
# bad input, and `sandpile analyze` end to end on a synthetic run folder.
sandpile_add_test(test_analysis_algorithms
  SOURCES test_energy_series.cpp test_spectrum.cpp test_power_law.cpp test_collapse.cpp
          test_angle_of_repose.cpp test_avalanches.cpp
  DEPS sandpile_analysis
  LABELS analysis TIMEOUT 120)

sandpile_add_test(test_analysis_command
  SOURCES test_analyze_command.cpp test_plot.cpp test_run_folder.cpp
  DEPS sandpile_analyze_command sandpile_analysis_io sandpile_plot nlohmann_json::nlohmann_json
  LABELS analysis TIMEOUT 120)
