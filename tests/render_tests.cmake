# Tests of render/ (OpenGL through OSMesa; no display needed).
find_package(GIF 5 REQUIRED)
t2m_add_test(render_test SOURCES render_test.cpp LIBS render GIF::GIF)
t2m_add_test(render_scene_test SOURCES render_scene_test.cpp LIBS render)
t2m_add_test(render_inputs_test SOURCES render_inputs_test.cpp LIBS render GIF::GIF)
t2m_add_test(render_playback_test SOURCES render_playback_test.cpp LIBS render)
t2m_add_test(render_window_test SOURCES render_window_test.cpp LIBS render)
if(TARGET t2m_viewer)  # app/viewer with Dear ImGui, drawn into OSMesa
  t2m_add_test(viewer_test SOURCES viewer_test.cpp LIBS t2m_viewer)
endif()
