# Analysis layer: algorithms on plain arrays, their file I/O, and the
# `sandpile analyze` command body. See docs/analysis-report.md.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(PkgConfig REQUIRED)
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3)

sandpile_add_library(sandpile_analysis
  SOURCES
    stats.cpp
    energy_series.cpp
    periods.cpp
    power_law_fit.cpp
    truncated_pareto_fit.cpp
    finite_size_scaling.cpp
    phase_plots.cpp
    spectrum.cpp
    avalanches.cpp
    rim_events.cpp
    pooled_events.cpp
    flank_check.cpp
    angle_of_repose.cpp
    pile_compare.cpp
    report.cpp
    rim_slope.cpp
    report_text.cpp
  DEPS Eigen3::Eigen PkgConfig::FFTW3 nlohmann_json::nlohmann_json)

# File reading/writing for the analysis (run folder in, report folder out).
sandpile_add_library(sandpile_analysis_io
  SOURCES run_folder.cpp
  DEPS sandpile_analysis)

# The body of `sandpile analyze DIR`; app/main.cpp wires it into the CLI.
# (sandpile_plot is defined in plot/, added after this folder; CMake resolves
# the name at generate time.)
# run_frames reads the frames (VTU, through io/run_reader) for the flank check.
find_package(VTK 9 REQUIRED COMPONENTS CommonCore CommonDataModel IOXML)
sandpile_add_library(sandpile_analyze_command
  SOURCES ${PROJECT_SOURCE_DIR}/app/analyze_command.cpp
          report_figures.cpp
          run_frames.cpp
          tilt_hysteresis.cpp
          tilt_report.cpp
  DEPS sandpile_analysis sandpile_analysis_io sandpile_plot sandpile_io)
# VTK headers are third-party: SYSTEM, so our warning flags stay quiet for them.
get_target_property(_sandpile_analysis_vtk_includes VTK::CommonCore INTERFACE_INCLUDE_DIRECTORIES)
target_include_directories(sandpile_analyze_command SYSTEM PRIVATE ${_sandpile_analysis_vtk_includes})
