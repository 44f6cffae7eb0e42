# Benchmarks of model/ (libtorch): one program per unit, timed on this 2-core machine.
t2m_add_bench(dataset_bench SOURCES dataset_bench.cpp LIBS t2m_dataset)
t2m_add_bench(text_bench SOURCES text_bench.cpp LIBS t2m_text)
# Torch's imported targets are directory-scoped: find it here for the torch-including programs.
find_package(Torch REQUIRED)
# nets::set_num_threads (model/t2m_nets.h, a torch header): the one thread setter.
t2m_add_bench(metrics_bench SOURCES metrics_bench.cpp LIBS model ${TORCH_LIBRARIES})
t2m_add_bench(model_bench SOURCES model_bench.cpp LIBS model ${TORCH_LIBRARIES})
# The bundled model (assets/default) is looked up in the source tree.
target_compile_definitions(model_bench PRIVATE T2M_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
if(TARGET t2m_trainer)
  t2m_add_bench(train_bench SOURCES train_bench.cpp LIBS t2m_trainer)
endif()
# One replication of `t2m eval` at the released sizes (torch-free program on the evaluation library).
if(TARGET t2m_evaluation)
  t2m_add_bench(eval_bench SOURCES eval_bench.cpp LIBS t2m_evaluation model)
endif()
# Timelines of prompts (docs/timeline.md): the measuring run of their transitions and segments
# (a program of its own, not a timing benchmark), and the timing of a 3-segment timeline.
if(TARGET t2m_evaluation)
  add_executable(timeline_quality timeline_quality.cpp)
  target_link_libraries(timeline_quality PRIVATE t2m_evaluation model t2m_train_data nlohmann_json::nlohmann_json)
  target_compile_definitions(timeline_quality PRIVATE T2M_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
t2m_add_bench(timeline_bench SOURCES timeline_bench.cpp LIBS model)
target_compile_definitions(timeline_bench PRIVATE T2M_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# Issue 14's soak on the bundled model (app/generation_soak.h; a plain program, not a timing benchmark).
if(TARGET t2m_generation)
  add_executable(worker_soak worker_soak.cpp)
  target_link_libraries(worker_soak PRIVATE t2m_generation)
  target_compile_definitions(worker_soak PRIVATE T2M_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_executable(worker_latency worker_latency.cpp)
  target_link_libraries(worker_latency PRIVATE t2m_generation)
  target_compile_definitions(worker_latency PRIVATE T2M_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
