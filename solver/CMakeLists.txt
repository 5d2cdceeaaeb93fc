find_package(Eigen3 3.3 REQUIRED NO_MODULE)
sandpile_add_library(sandpile_solver
  SOURCES clump.cpp contact_model.cpp fill.cpp gravity.cpp insertion.cpp resolve_model.cpp pair_chunks.cpp flow_monitor.cpp contact_law_check.cpp run_loop.cpp
  DEPS Eigen3::Eigen OpenMP::OpenMP_CXX)

# The batched pair stage (solver/simd): xsimd (header-only), one unit per
# instruction set, chosen at run time; none of them is built with FMA
# contraction, so each lane rounds as the scalar loop does (bit-identical).
# (Only its headers: Debian's xsimd CMake target drags in -lxtl, which it
# does not need.)
find_path(XSIMD_INCLUDE_DIR xsimd/xsimd.hpp REQUIRED)
target_sources(sandpile_solver PRIVATE simd/pair_kernel.cpp)
target_include_directories(sandpile_solver SYSTEM PUBLIC ${XSIMD_INCLUDE_DIR})
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64|amd64")
  target_sources(sandpile_solver PRIVATE simd/pair_kernel_sse2.cpp simd/pair_kernel_avx2.cpp simd/pair_kernel_avx512.cpp)
  target_compile_definitions(sandpile_solver PRIVATE SANDPILE_SIMD_X86=1)
  set_source_files_properties(simd/pair_kernel_sse2.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off;-fno-math-errno")
  set_source_files_properties(simd/pair_kernel_avx2.cpp PROPERTIES COMPILE_OPTIONS "-mavx2;-ffp-contract=off;-fno-math-errno")
  # (-mavx512f brings FMA with it: -ffp-contract=off keeps every product
  # and sum rounded on its own, as in the scalar loop. GCC 12's
  # avx512fintrin.h initialises its undefined registers from themselves,
  # which -Wuninitialized reports wherever they are inlined; the same code
  # is checked with those warnings on in the AVX2 and SSE2 units.)
  set_source_files_properties(simd/pair_kernel_avx512.cpp PROPERTIES COMPILE_OPTIONS
    "-mavx512f;-mavx512cd;-mavx512dq;-mavx512bw;-mavx512vl;-ffp-contract=off;-fno-math-errno;-Wno-uninitialized;-Wno-maybe-uninitialized")
endif()
# The shared contact law must not convert floating-point values implicitly
# (a missing built-in would bind to C's int abs(int)): contact_law_check.cpp
# instantiates all of it with the warning made an error.
set_source_files_properties(contact_law_check.cpp PROPERTIES COMPILE_OPTIONS "-Wfloat-conversion;-Wconversion;-Werror=float-conversion;-Werror=conversion")
# The force loops never read errno: without it sqrt is one instruction, not
# a call guarded by a negative-argument check (results are unchanged).
# The CPU backend, one file a stage (solver/cpu/cpu_solver.h).
set(SANDPILE_CPU_STAGES cpu/cpu_backend.cpp cpu/solver.cpp cpu/state.cpp cpu/checkpoint.cpp cpu/fused_passes.cpp
    cpu/neighbour_lists.cpp cpu/contact_history.cpp cpu/pair_stage.cpp cpu/wall_contacts.cpp cpu/integrators.cpp
    cpu/sleep_regions.cpp cpu/watchdog.cpp cpu/domain.cpp cpu/insert_due.cpp)
target_sources(sandpile_solver PRIVATE ${SANDPILE_CPU_STAGES})
set_source_files_properties(${SANDPILE_CPU_STAGES} PROPERTIES COMPILE_OPTIONS "-fno-math-errno")
