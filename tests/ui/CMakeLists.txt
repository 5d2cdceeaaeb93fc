# GUI tests: QTest-driven panels and screenshot regression tests
# against tests/baselines/, each test under its own Xvfb (run_under_xvfb.sh is
# the tests' launcher, also for gtest discovery, where it needs no display).
if(NOT TARGET sandpile_ui OR NOT TARGET sandpile-gui)
  return()
endif()
find_package(Qt6 REQUIRED COMPONENTS Test)
set(CMAKE_AUTOMOC ON)
# Initialises CROSSCOMPILING_EMULATOR of the test target: ctest and gtest
# discovery start the binary through the Xvfb wrapper.
set(CMAKE_CROSSCOMPILING_EMULATOR ${CMAKE_CURRENT_SOURCE_DIR}/run_under_xvfb.sh)
sandpile_add_test(ui_gui_tests
  SOURCES gui_test_main.cpp test_panels.cpp test_materials.cpp test_run.cpp test_screenshots.cpp test_avalanches.cpp test_gpu_run.cpp test_bad_files.cpp test_substep_run.cpp
  DEPS sandpile_ui Qt6::Test
  LABELS gui TIMEOUT 170)
unset(CMAKE_CROSSCOMPILING_EMULATOR)
add_dependencies(ui_gui_tests sandpile-gui)
target_compile_definitions(ui_gui_tests PRIVATE
  SANDPILE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SANDPILE_GUI_EXE="$<TARGET_FILE:sandpile-gui>"
  SANDPILE_TEST_OUTPUT_DIR="${CMAKE_CURRENT_BINARY_DIR}/output")
# The substep test compares the GUI's run with the CLI's on the same scene.
if(TARGET sandpile)
  add_dependencies(ui_gui_tests sandpile)
  target_compile_definitions(ui_gui_tests PRIVATE SANDPILE_EXE="$<TARGET_FILE:sandpile>")
endif()

# the Run dock with a fill.mode "continuous" scene (its own binary
# under Xvfb, like ui_gui_tests).
set(CMAKE_CROSSCOMPILING_EMULATOR ${CMAKE_CURRENT_SOURCE_DIR}/run_under_xvfb.sh)
sandpile_add_test(ui_continuous_tests
  SOURCES gui_test_main.cpp test_continuous_run.cpp
  DEPS sandpile_ui Qt6::Test
  LABELS gui TIMEOUT 170)
unset(CMAKE_CROSSCOMPILING_EMULATOR)
target_compile_definitions(ui_continuous_tests PRIVATE
  SANDPILE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SANDPILE_TEST_OUTPUT_DIR="${CMAKE_CURRENT_BINARY_DIR}/output")
