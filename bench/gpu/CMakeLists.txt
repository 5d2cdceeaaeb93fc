# GPU benchmarks. Added by bench/CMakeLists.txt (add_subdirectory(gpu)).
#
# sandpile-gpu-bench: lean, to carry to a machine with a real GPU. Our
# libraries are static, libstdc++/libgcc are linked statically, unused
# libraries (libgomp) are dropped with --as-needed, and libepoxy.so.0 is
# copied beside the binary (RPATH $ORIGIN): at run time it needs only libc,
# libEGL and libGL (libepoxy loads those itself). Copy the folder
# bench/gpu/lean/ of the build tree.
add_executable(sandpile-gpu-bench gpu_bench_main.cpp)
target_compile_options(sandpile-gpu-bench PRIVATE ${SANDPILE_WARNINGS})
target_link_libraries(sandpile-gpu-bench PRIVATE sandpile_gpu)
target_link_options(sandpile-gpu-bench PRIVATE -Wl,--as-needed -static-libstdc++ -static-libgcc)
set_target_properties(sandpile-gpu-bench PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/lean
  BUILD_RPATH "$ORIGIN"
  INSTALL_RPATH "$ORIGIN")
find_library(SANDPILE_EPOXY_SO NAMES libepoxy.so.0 PATHS ${EPOXY_LIBRARY_DIRS} /usr/lib/x86_64-linux-gnu NO_CACHE)
if(SANDPILE_EPOXY_SO)
  add_custom_command(TARGET sandpile-gpu-bench POST_BUILD
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${SANDPILE_EPOXY_SO} ${CMAKE_CURRENT_BINARY_DIR}/lean/libepoxy.so.0
    VERBATIM)
endif()

find_package(benchmark QUIET)
if(benchmark_FOUND)
  add_executable(bench_gpu gpu_benchmark.cpp)
  target_compile_options(bench_gpu PRIVATE ${SANDPILE_WARNINGS})
  target_link_libraries(bench_gpu PRIVATE sandpile_gpu benchmark::benchmark)
endif()
