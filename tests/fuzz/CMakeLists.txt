# Fuzz runs in the test suite (docs/bad-input.md): fuzz/ is built with clang
# (libFuzzer, ASan, UBSan) as an external project beside this build, and each
# target replays its regressions and then fuzzes for SANDPILE_FUZZ_SECONDS
# under ctest label `fuzz` (part of scripts/test.sh's default selection).
if(NOT SANDPILE_BUILD_FUZZERS)
  return()
endif()
find_program(SANDPILE_CLANGXX NAMES clang++ clang++-14)
set(_fuzzer_lib "")
if(SANDPILE_CLANGXX)
  execute_process(COMMAND ${SANDPILE_CLANGXX} -print-file-name=libclang_rt.fuzzer-x86_64.a
                  OUTPUT_VARIABLE _fuzzer_lib OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
endif()
if(NOT SANDPILE_CLANGXX OR NOT EXISTS "${_fuzzer_lib}")
  message(FATAL_ERROR "SANDPILE_BUILD_FUZZERS needs clang++ with libFuzzer (Debian: apt-get install clang libclang-rt-14-dev, "
                      "as scripts/install-deps.sh does), or configure with -DSANDPILE_BUILD_FUZZERS=OFF")
endif()

include(ExternalProject)
set(_fuzz_bin ${CMAKE_CURRENT_BINARY_DIR}/build)
ExternalProject_Add(sandpile_fuzzers
  SOURCE_DIR ${PROJECT_SOURCE_DIR}/fuzz
  BINARY_DIR ${_fuzz_bin}
  CMAKE_GENERATOR ${CMAKE_GENERATOR}
  CMAKE_ARGS -DCMAKE_CXX_COMPILER=${SANDPILE_CLANGXX} -DCMAKE_BUILD_TYPE=RelWithDebInfo
  BUILD_COMMAND ${CMAKE_COMMAND} --build <BINARY_DIR> --parallel 2
  BUILD_ALWAYS ON
  INSTALL_COMMAND ""
  USES_TERMINAL_BUILD OFF)

set(SANDPILE_FUZZ_SECONDS 60 CACHE STRING "Seconds each fuzz target runs under ctest")
foreach(target scene energy_csv)
  set(_name fuzz_${target})
  add_test(NAME ${_name}
           COMMAND ${PROJECT_SOURCE_DIR}/fuzz/run_fuzzer.sh ${_fuzz_bin}/${target}_fuzzer ${target} ${SANDPILE_FUZZ_SECONDS}
                   ${CMAKE_CURRENT_BINARY_DIR}/work/${target})
  math(EXPR _timeout "${SANDPILE_FUZZ_SECONDS} + 120")
  set_tests_properties(${_name} PROPERTIES LABELS fuzz TIMEOUT ${_timeout})
endforeach()
