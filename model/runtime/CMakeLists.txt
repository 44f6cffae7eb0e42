# model/runtime/: the inference runtime, free of torch (tests/runtime_link_test builds and links it
# without libtorch): the thread pool every inference stage shares, and what `t2m info` reports of the
# CPU and the libraries found at run time.
find_package(Threads REQUIRED)
add_library(t2m_runtime STATIC thread_pool.cpp system_info.cpp torch_random.cpp huge_pages.cpp)
target_include_directories(t2m_runtime PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(t2m_runtime PUBLIC skeleton Threads::Threads PRIVATE ${CMAKE_DL_LIBS})
# torch_random.cpp reproduces torch's float arithmetic operation by operation, its fused
# multiply-adds written out: the compiler must fuse nothing itself.
set_source_files_properties(torch_random.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
