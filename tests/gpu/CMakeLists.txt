# GPU backend tests: Mesa llvmpipe through a surfaceless EGL context here and
# in CI (they skip only when no EGL display at all can be opened).
sandpile_add_test(test_gpu
  SOURCES test_gpu_context.cpp test_gpu_collisions.cpp test_gpu_funnel.cpp test_gpu_scale.cpp test_gpu_contact_history.cpp
    test_gpu_continuous_fill.cpp test_gpu_storage.cpp
  DEPS sandpile_gpu
  LABELS gpu
  TIMEOUT 400)
