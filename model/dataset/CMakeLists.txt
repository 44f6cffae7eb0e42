# model/dataset/: the text-motion dataset builder (`t2m dataset build|info`). No torch.
find_package(Threads REQUIRED)

add_library(t2m_dataset STATIC
  labels.cpp
  captions.cpp
  directions.cpp
  windows.cpp
  splits.cpp
  statistics.cpp
  text_lines.cpp
  sources.cpp
  layout_writer.cpp
  tokens.cpp
  builder.cpp
  info.cpp
)
target_include_directories(t2m_dataset PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(t2m_dataset PUBLIC skeleton t2m_text PRIVATE nlohmann_json::nlohmann_json Threads::Threads)
