# Benchmarks of skeleton/ (features <-> joints).
t2m_add_bench(skeleton_bench SOURCES skeleton_bench.cpp LIBS skeleton)
t2m_add_bench(io_bench SOURCES io_bench.cpp LIBS skeleton)
t2m_add_bench(gltf_bench SOURCES gltf_bench.cpp LIBS skeleton)
