sandpile_add_test(test_cli
  SOURCES test_cli.cpp
  DEPS nlohmann_json::nlohmann_json
  LABELS app)
target_compile_definitions(test_cli PRIVATE SANDPILE_EXE="$<TARGET_FILE:sandpile>")
add_dependencies(test_cli sandpile)
