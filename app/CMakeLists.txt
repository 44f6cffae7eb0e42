find_package(CLI11 REQUIRED)

add_executable(t2m
  main.cpp
  cmd_info.cpp
  cmd_motion.cpp
)
target_include_directories(t2m PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(t2m PRIVATE T2M_VERSION="${PROJECT_VERSION}"
                                       T2M_BUILD_TYPE="${CMAKE_BUILD_TYPE}")
target_link_libraries(t2m PRIVATE skeleton CLI11::CLI11)
if(TARGET model)
  target_link_libraries(t2m PRIVATE model)
endif()
if(TARGET render)
  target_link_libraries(t2m PRIVATE render)
endif()
