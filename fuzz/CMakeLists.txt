# Fuzz targets (docs/bad-input.md): libFuzzer with ASan and UBSan, built with
# Debian's clang. A project of its own, because the main build may use GCC:
# tests/fuzz/CMakeLists.txt builds it as an external project when
# SANDPILE_BUILD_FUZZERS is ON and runs each target for a fixed time under
# ctest (label `fuzz`). By hand:
#   cmake -S fuzz -B build-fuzz -G Ninja -DCMAKE_CXX_COMPILER=clang++ && cmake --build build-fuzz
#   fuzz/run_fuzzer.sh build-fuzz/scene_fuzzer scene 60
cmake_minimum_required(VERSION 3.25)
project(SandpileFuzz LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "the fuzz targets need clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++ (Debian: apt-get install clang libclang-rt-14-dev)")
endif()
find_package(nlohmann_json 3 REQUIRED)

get_filename_component(SANDPILE_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/.. ABSOLUTE)
set(FUZZ_FLAGS -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g -O1)
set(FUZZ_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wno-unknown-pragmas)

# The built-in default scene, embedded as in io/CMakeLists.txt (scene_json.cpp links against it).
set(DEFAULT_SCENE_CPP ${CMAKE_CURRENT_BINARY_DIR}/default_scene_text.cpp)
add_custom_command(
  OUTPUT ${DEFAULT_SCENE_CPP}
  COMMAND ${CMAKE_COMMAND} -DINPUT=${SANDPILE_ROOT}/resources/scenes/default.json -DOUTPUT=${DEFAULT_SCENE_CPP}
          -P ${SANDPILE_ROOT}/io/embed_text.cmake
  DEPENDS ${SANDPILE_ROOT}/resources/scenes/default.json ${SANDPILE_ROOT}/io/embed_text.cmake
  VERBATIM)

function(sandpile_fuzzer name)
  add_executable(${name} ${ARGN})
  target_include_directories(${name} PRIVATE ${SANDPILE_ROOT})
  target_compile_options(${name} PRIVATE ${FUZZ_FLAGS} ${FUZZ_WARNINGS})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(${name} PRIVATE nlohmann_json::nlohmann_json)
endfunction()

# Scene text -> parse -> validate -> resolved JSON -> parse again.
sandpile_fuzzer(scene_fuzzer scene_fuzzer.cpp
  ${SANDPILE_ROOT}/io/scene_json.cpp ${SANDPILE_ROOT}/io/json_text.cpp ${SANDPILE_ROOT}/io/scene_reader.cpp
  ${SANDPILE_ROOT}/io/scene_validate.cpp ${SANDPILE_ROOT}/io/pair_coefficients.cpp ${DEFAULT_SCENE_CPP})

# energy.csv text -> EnergySeries (the reader of `sandpile analyze`), and the
# same bytes through the final_grains.csv reader.
sandpile_fuzzer(energy_csv_fuzzer energy_csv_fuzzer.cpp
  ${SANDPILE_ROOT}/analysis/energy_series.cpp ${SANDPILE_ROOT}/analysis/stats.cpp
  ${SANDPILE_ROOT}/analysis/run_folder.cpp)
