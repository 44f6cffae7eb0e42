# model/: libtorch networks, bundles, sampling, training, evaluation (no GL).
# The text front end in model/text/ is free of torch so that the app and its tests compile fast.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/text/CMakeLists.txt)
  add_subdirectory(text)
endif()

find_package(Torch REQUIRED)

# Sources of the torch library; each unit adds its own line.
set(T2M_MODEL_SOURCES
)

if(T2M_MODEL_SOURCES)
  add_library(model STATIC ${T2M_MODEL_SOURCES})
  target_include_directories(model PUBLIC ${PROJECT_SOURCE_DIR})
  # Torch headers stay out of public headers; only model/*.cpp include them.
  target_link_libraries(model PUBLIC skeleton nlohmann_json::nlohmann_json PRIVATE ${TORCH_LIBRARIES})
  target_precompile_headers(model PRIVATE <torch/torch.h>)
endif()
