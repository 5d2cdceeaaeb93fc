# The one plotting layer: Qt6 Charts rendered offscreen to PNG for
# `sandpile analyze`, and the same charts for the GUI's energy and spectra panels.
find_package(Qt6 REQUIRED COMPONENTS Core Gui Widgets Charts)
sandpile_add_library(sandpile_plot
  SOURCES plot_spec.cpp chart_builder.cpp render_png.cpp
  DEPS Qt6::Core Qt6::Gui Qt6::Widgets Qt6::Charts)
