# ParaView integration tests (docs/paraview.md), run with the real pvbatch.
# Debian 12: paraview from apt, python3-paraview unpacked into
# /opt/sandpile/paraview-python by scripts/install-deps.sh (it conflicts with
# python3-vtk9, which libvtk9-dev needs).
# Without a working pvbatch these tests FAIL, they never skip.
set(SANDPILE_PVBATCH "" CACHE FILEPATH "pvbatch for the paraview tests (default: $SANDPILE_PVBATCH, then pvbatch on PATH)")

add_executable(pv_write_variants write_variants.cpp)
target_compile_options(pv_write_variants PRIVATE ${SANDPILE_WARNINGS})
target_link_libraries(pv_write_variants PRIVATE sandpile_io sandpile_solver)

set(_pv_runner ${CMAKE_CURRENT_SOURCE_DIR}/run_pv_test.sh)
set(_pv_env "SANDPILE_PVBATCH_CMAKE=${SANDPILE_PVBATCH}" "SANDPILE_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
            "OMPI_ALLOW_RUN_AS_ROOT=1" "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1" "OMP_WAIT_POLICY=PASSIVE")

# sandpile run on a small funnel scene, checked and rendered by pvbatch.
if(TARGET sandpile)
  add_test(NAME paraview_run_check
           COMMAND ${_pv_runner} serial $<TARGET_FILE:sandpile> ${CMAKE_CURRENT_BINARY_DIR}/run_check)
  set_tests_properties(paraview_run_check PROPERTIES LABELS paraview TIMEOUT 300 ENVIRONMENT "${_pv_env}")
endif()
# The same frames written per sphere, partitioned (4 pieces) and per grain;
# the partitioned series read by `mpiexec -n 2 pvbatch` against the serial one.
add_test(NAME paraview_partitioned_mpi
         COMMAND ${_pv_runner} parallel $<TARGET_FILE:pv_write_variants> ${CMAKE_CURRENT_BINARY_DIR}/variants)
set_tests_properties(paraview_partitioned_mpi PROPERTIES
                     LABELS paraview TIMEOUT 300 ENVIRONMENT "${_pv_env}")

# The writer itself, without ParaView: label io, so CPU-only CI runs it.
sandpile_add_test(pvtu_writer_tests
  SOURCES test_pvtu_writer.cpp
  DEPS sandpile_io
  LABELS io TIMEOUT 60)
