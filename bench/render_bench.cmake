# Benchmarks of render/ (OSMesa, llvmpipe): viewer scene frame rate and headless figure time.
t2m_add_bench(render_bench SOURCES render_bench.cpp LIBS render)
