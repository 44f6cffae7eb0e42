# Tests of app/ units that need no window (the viewer's frame test is in render_tests.cmake).
# generation_worker_test also runs under ThreadSanitizer: configure with -DT2M_TSAN=ON
# -DT2M_BUILD_RENDER=OFF and build only this target (libtorch itself is not instrumented; the
# fixture sampler runs on one intra-op thread, so no torch pool is involved).
if(TARGET t2m_generation)
  t2m_add_test(generation_worker_test SOURCES generation_worker_test.cpp LIBS t2m_generation)
  t2m_add_test(sample_export_test SOURCES sample_export_test.cpp LIBS t2m_generation)
  t2m_add_test(timeline_panel_test SOURCES timeline_panel_test.cpp LIBS t2m_generation)  # the viewer's Timeline rows
  # A viewer timeline against `t2m sample --timeline`'s files (skipped where t2m is not built).
  if(TARGET t2m)
    target_compile_definitions(generation_worker_test PRIVATE T2M_CLI="$<TARGET_FILE:t2m>")
  endif()
  # Issue 14's soak: 1,000 generations through the worker on the fixture bundle (app/generation_soak.h).
  t2m_add_test(generation_soak_test SOURCES generation_soak_test.cpp LIBS t2m_generation)
endif()
# glTF export through the CLI, the Khronos validator on every kind of glTF file written (issue 16).
if(TARGET t2m AND TARGET t2m_generation)
  t2m_add_test(gltf_export_cli_test SOURCES gltf_export_cli_test.cpp LIBS skeleton)
  target_compile_definitions(gltf_export_cli_test PRIVATE T2M_CLI="$<TARGET_FILE:t2m>")
  add_dependencies(gltf_export_cli_test t2m)
endif()
# The one generation pipeline against Sampler, the worker and t2m eval's generator (model/generation.h).
if(TARGET t2m_generation AND TARGET t2m_evaluation)
  t2m_add_test(generation_test SOURCES generation_test.cpp LIBS t2m_generation t2m_evaluation model ${TORCH_LIBRARIES})
  # `t2m sample`'s files under other BLAS cores and kernel paths (skipped where t2m is not built).
  if(TARGET t2m)
    target_compile_definitions(generation_test PRIVATE T2M_CLI="$<TARGET_FILE:t2m>")
    add_dependencies(generation_test t2m)
  endif()
endif()
# Timeline transitions on the bundled model (model/timeline.h, docs/timeline.md).
if(TARGET t2m_generation)
  t2m_add_test(timeline_test SOURCES timeline_test.cpp LIBS t2m_generation model)
  if(TARGET t2m)
    target_compile_definitions(timeline_test PRIVATE T2M_CLI="$<TARGET_FILE:t2m>")
    add_dependencies(timeline_test t2m)
  endif()
endif()
# t2m hands train and eval to t2m-torch and loads no libtorch itself (app/torch_commands.h).
if(TARGET t2m AND TARGET t2m-torch)
  t2m_add_test(torch_commands_test SOURCES torch_commands_test.cpp LIBS skeleton t2m_dataset)
  target_compile_definitions(torch_commands_test PRIVATE T2M_CLI="$<TARGET_FILE:t2m>")
  add_dependencies(torch_commands_test t2m t2m-torch)
endif()
