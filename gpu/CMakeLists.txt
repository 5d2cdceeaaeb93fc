# sandpile_gpu: the OpenGL 4.3 compute backend (headless EGL or a current context).
find_package(PkgConfig REQUIRED)
pkg_check_modules(EPOXY REQUIRED IMPORTED_TARGET epoxy)

# The kernels and the shared contact law, embedded as strings at build time so
# the GLSL that runs is always the GLSL in the tree (formulas cannot drift).
set(SANDPILE_GPU_GLSL
  solver/shared/contact_law.glsl
  gpu/shaders/prelude.glsl
  gpu/shaders/common.glsl
  gpu/shaders/begin_step.comp
  gpu/shaders/update_spheres.comp
  gpu/shaders/scan_blocks.comp
  gpu/shaders/scan_add.comp
  gpu/shaders/scatter.comp
  gpu/shaders/sort_buckets.comp
  gpu/shaders/sphere_contacts.comp
  gpu/shaders/grain_update.comp
  gpu/shaders/latch.comp
  gpu/shaders/energy_partial.comp
  gpu/shaders/energy_final.comp
  gpu/shaders/reorder_keys.comp
  gpu/shaders/bitonic_step.comp
  gpu/shaders/reorder_counts.comp
  gpu/shaders/reorder_copy.comp
  gpu/shaders/reorder_spheres.comp
  gpu/shaders/insertion_near.comp)
set(glsl_abs "")
foreach(f ${SANDPILE_GPU_GLSL})
  list(APPEND glsl_abs ${PROJECT_SOURCE_DIR}/${f})
endforeach()
set(embedded ${CMAKE_CURRENT_BINARY_DIR}/embedded_shaders.cpp)
string(REPLACE ";" "|" glsl_arg "${SANDPILE_GPU_GLSL}")
add_custom_command(OUTPUT ${embedded}
  COMMAND ${CMAKE_COMMAND} -DOUT=${embedded} -DROOT=${PROJECT_SOURCE_DIR} "-DFILES=${glsl_arg}"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_shaders.cmake
  DEPENDS ${glsl_abs} ${CMAKE_CURRENT_SOURCE_DIR}/embed_shaders.cmake
  COMMENT "Embedding GLSL kernels"
  VERBATIM)

sandpile_add_library(sandpile_gpu
  SOURCES gl_context.cpp shader_program.cpp gpu_kernels.cpp gpu_solver.cpp gpu_storage.cpp gpu_support.cpp gpu_watch.cpp ${embedded}
  DEPS sandpile_solver PkgConfig::EPOXY)
