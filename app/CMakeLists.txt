find_package(CLI11 REQUIRED)

add_executable(t2m
  main.cpp
  cmd_info.cpp
  cmd_motion.cpp
)
# t2m itself never links libtorch: train and eval are t2m-torch's (app/torch_commands.h).
target_include_directories(t2m PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(t2m PRIVATE T2M_VERSION="${PROJECT_VERSION}"
                                       T2M_BUILD_TYPE="${CMAKE_BUILD_TYPE}")
target_link_libraries(t2m PRIVATE skeleton CLI11::CLI11)
if(TARGET t2m_infer)
  target_link_libraries(t2m PRIVATE t2m_infer)
  # t2m bundle check / length / sample; the default bundle is the one shipped in the source tree.
  target_sources(t2m PRIVATE cmd_bundle.cpp cmd_sample.cpp)
  target_compile_definitions(t2m PRIVATE T2M_HAVE_BUNDLE=1
                                         T2M_DEFAULT_BUNDLE="${PROJECT_SOURCE_DIR}/assets/default")
  # Sampling off the UI thread (generation_worker.h) and the sample files of t2m sample / the viewer
  # (sample_export.h): torch-free headers over the model library.
  find_package(Threads REQUIRED)
  add_library(t2m_generation STATIC generation_worker.cpp generation_soak.cpp sample_export.cpp timeline_export.cpp timeline_panel.cpp)
  target_include_directories(t2m_generation PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(t2m_generation PUBLIC t2m_infer Threads::Threads PRIVATE nlohmann_json::nlohmann_json)
  target_link_libraries(t2m PRIVATE t2m_generation)
endif()
if(TARGET render)
  target_link_libraries(t2m PRIVATE render)
  target_sources(t2m PRIVATE cmd_render.cpp)
  target_compile_definitions(t2m PRIVATE T2M_HAVE_RENDER=1)
  # t2m view: Dear ImGui (Debian libimgui-dev) with its GLFW and OpenGL 3 backends compiled from the
  # shipped sources against the project's glad loader (the copies inside libimgui.a load GL through
  # libGL, which would not work in an OSMesa context).
  find_package(PkgConfig REQUIRED)
  find_package(glfw3 3.3 REQUIRED)
  pkg_check_modules(IMGUI IMPORTED_TARGET imgui)
  set(T2M_IMGUI_BACKENDS /usr/share/doc/libimgui-dev/examples/backends CACHE PATH "Dear ImGui backend sources")
  find_path(T2M_IMGUI_BACKEND_INCLUDE imgui_impl_glfw.h PATH_SUFFIXES imgui/backends)
  # The viewer generates from text, so it needs the model layer too.
  if(IMGUI_FOUND AND T2M_IMGUI_BACKEND_INCLUDE AND EXISTS ${T2M_IMGUI_BACKENDS}/imgui_impl_opengl3.cpp
     AND TARGET t2m_generation AND TARGET t2m_dataset)
    add_library(t2m_imgui_backends STATIC ${T2M_IMGUI_BACKENDS}/imgui_impl_glfw.cpp
                                          ${T2M_IMGUI_BACKENDS}/imgui_impl_opengl3.cpp)
    target_compile_definitions(t2m_imgui_backends PRIVATE IMGUI_IMPL_OPENGL_LOADER_CUSTOM GLFW_INCLUDE_NONE)
    target_compile_options(t2m_imgui_backends PRIVATE -include glad/gl.h -w)  # third-party code: no warnings
    target_include_directories(t2m_imgui_backends PUBLIC ${T2M_IMGUI_BACKEND_INCLUDE})
    target_link_libraries(t2m_imgui_backends PUBLIC PkgConfig::IMGUI t2m_glad glfw)
    add_library(t2m_viewer STATIC viewer.cpp imgui_input.cpp)  # the window contents, also drawn into OSMesa by tests
    target_include_directories(t2m_viewer PUBLIC ${PROJECT_SOURCE_DIR})
    target_link_libraries(t2m_viewer PUBLIC render t2m_imgui_backends t2m_generation PRIVATE t2m_dataset)
    target_sources(t2m PRIVATE cmd_view.cpp)
    target_link_libraries(t2m PRIVATE t2m_viewer)
    target_compile_definitions(t2m PRIVATE T2M_HAVE_VIEW=1)
  else()
    message(STATUS "libimgui-dev or the model layer not found: t2m view is left out")
  endif()
endif()
if(TARGET t2m_dataset)
  target_sources(t2m PRIVATE cmd_dataset.cpp)
  target_link_libraries(t2m PRIVATE t2m_dataset)
  target_compile_definitions(t2m PRIVATE T2M_HAVE_DATASET=1)
endif()
# t2m-torch: `t2m train <stage>|all` (model/trainer.h) and `t2m eval` (model/evaluation.h), on
# libtorch; t2m hands those two commands over to it (exec), so it is built beside t2m.
if(TARGET t2m_trainer OR TARGET t2m_evaluation)
  add_executable(t2m-torch main.cpp cmd_libraries.cpp)
  target_include_directories(t2m-torch PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(t2m-torch PRIVATE T2M_TORCH_PROGRAM=1 T2M_VERSION="${PROJECT_VERSION}"
                                               T2M_DEFAULT_BUNDLE="${PROJECT_SOURCE_DIR}/assets/default")
  target_link_libraries(t2m-torch PRIVATE skeleton model CLI11::CLI11)
  target_sources(t2m PRIVATE torch_commands.cpp)
  target_compile_definitions(t2m PRIVATE T2M_TORCH_COMMANDS_ELSEWHERE=1)
  add_dependencies(t2m t2m-torch)
endif()
if(TARGET t2m_trainer)
  target_sources(t2m-torch PRIVATE cmd_train.cpp)
  target_link_libraries(t2m-torch PRIVATE t2m_trainer)
  target_compile_definitions(t2m-torch PRIVATE T2M_HAVE_TRAIN=1)
endif()
if(TARGET t2m_evaluation)
  target_sources(t2m-torch PRIVATE cmd_eval.cpp)
  target_link_libraries(t2m-torch PRIVATE t2m_evaluation)
  target_compile_definitions(t2m-torch PRIVATE T2M_HAVE_EVAL=1)
endif()
