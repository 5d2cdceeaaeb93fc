sandpile_add_test(io_scene_tests
  SOURCES test_scene_json.cpp test_scene_invalid.cpp test_scene_bad_text.cpp
  DEPS sandpile_io
  LABELS io TIMEOUT 60)
target_compile_definitions(io_scene_tests PRIVATE SANDPILE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

sandpile_add_test(io_output_tests
  SOURCES test_atomic_file.cpp test_run_folder.cpp test_funnel_mesh.cpp test_run_pipeline.cpp test_run_reader.cpp
  DEPS sandpile_io
  LABELS io TIMEOUT 60)
target_compile_definitions(io_output_tests PRIVATE SANDPILE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# checkpoint.bin (sandpile run --resume): round trip and refusal of bad files.
sandpile_add_test(io_checkpoint_tests
  SOURCES test_checkpoint_file.cpp
  DEPS sandpile_io
  LABELS io TIMEOUT 60)
