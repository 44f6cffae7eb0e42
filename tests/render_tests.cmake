# Tests of render/ (OpenGL through OSMesa; no display needed).
find_package(GIF 5 REQUIRED)
t2m_add_test(render_test SOURCES render_test.cpp LIBS render GIF::GIF)
t2m_add_test(render_scene_test SOURCES render_scene_test.cpp LIBS render)
t2m_add_test(render_inputs_test SOURCES render_inputs_test.cpp LIBS render GIF::GIF)
t2m_add_test(render_playback_test SOURCES render_playback_test.cpp LIBS render)
t2m_add_test(render_input_queue_test SOURCES render_input_queue_test.cpp LIBS render)
t2m_add_test(osmesa_library_test SOURCES osmesa_library_test.cpp LIBS render)
# Under ASan, Mesa's GLX driver (loaded for the Xvfb window) leaks 240 bytes and is unloaded
# before LeakSanitizer looks, so its frames are "<unknown module>" that no suppression can name:
# leak checking is off for this one test; every other ASan and UBSan check stays on.
if(T2M_SANITIZE)
  set(T2M_WINDOW_TEST_ENV "ASAN_OPTIONS=detect_leaks=0:halt_on_error=1:strict_string_checks=1")
endif()
t2m_add_test(render_window_test SOURCES render_window_test.cpp LIBS render ENV ${T2M_WINDOW_TEST_ENV})
if(TARGET t2m_viewer)  # app/viewer with Dear ImGui, drawn into OSMesa
  t2m_add_test(viewer_test SOURCES viewer_test.cpp LIBS t2m_viewer)
  # t2m view driven by xdotool under a private Xvfb (skips without xvfb, xdotool, imagemagick).
  # Its t2m child opens a GLX window too: the same Mesa leak, the same setting (inherited by the child).
  t2m_add_test(viewer_scripted_test SOURCES viewer_scripted_test.cpp LIBS render nlohmann_json::nlohmann_json
               ENV ${T2M_WINDOW_TEST_ENV})
  target_compile_definitions(viewer_scripted_test PRIVATE T2M_BINARY="$<TARGET_FILE:t2m>")
  add_dependencies(viewer_scripted_test t2m)
endif()
