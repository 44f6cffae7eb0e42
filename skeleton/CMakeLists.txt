# skeleton/: pure C++17 and GLM. No torch, no GL.
add_library(skeleton STATIC
  atomic_file.cpp
  skeleton_def.cpp
  kinematics.cpp
  features.cpp
  npy.cpp
  bvh.cpp
  rig_map.cpp
  bvh_writer.cpp
  rig_animation.cpp
  resample.cpp
  gltf_writer.cpp
  gltf_reader.cpp
  progress.cpp
  motion_file.cpp
  motion_descriptors.cpp
  transitions.cpp
)
target_include_directories(skeleton PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(skeleton PUBLIC glm::glm ZLIB::ZLIB PRIVATE nlohmann_json::nlohmann_json)
