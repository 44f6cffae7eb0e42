# model/: libtorch networks, bundles, sampling, training, evaluation (no GL).
# The text front end in model/text/ is free of torch so that the app and its tests compile fast.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/text/CMakeLists.txt)
  add_subdirectory(text)
endif()
# The dataset builder (t2m dataset build|info), torch-free as well.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/dataset/CMakeLists.txt)
  add_subdirectory(dataset)
endif()

# The official training data handling (train_data.h), torch-free: loaders, crops, batches.
if(TARGET t2m_dataset)
  find_package(Threads REQUIRED)
  add_library(t2m_train_data STATIC train_data.cpp caption_count.cpp)
  target_include_directories(t2m_train_data PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(t2m_train_data PUBLIC skeleton t2m_text t2m_dataset Threads::Threads)
endif()

# The safetensors format without torch: bundles, CLI inspection and the evaluator read it cheaply.
add_library(safetensors STATIC safetensors.cpp)
target_include_directories(safetensors PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(safetensors PUBLIC skeleton PRIVATE nlohmann_json::nlohmann_json)

# The inference runtime (model/runtime/): torch-free; its thread pool and the CPU/library facts.
add_subdirectory(runtime)

# Batched matrix-vector products for the generator's step loop (batched_gemv.h) and the snippet
# decoder and encoder, bidirectional GRU, text encoder front, MLP heads, length estimator and the
# evaluator's encoders built on them (snippet_decoder.h, snippet_encoder.h, bigru.h,
# text_gru_encoder.h, mlp_head.h, length_estimator.h, matching_encoders.h), torch-free. No
# contraction of a*b+c into FMA: the AVX2, AVX-512 and portable code must round the same way.
add_library(t2m_gemv STATIC batched_gemv.cpp gru_gates.cpp row_norm.cpp panel_gemm.cpp linear_rows.cpp snippet_decoder.cpp snippet_encoder.cpp bigru.cpp text_gru_encoder.cpp
            mlp_head.cpp length_estimator.cpp matching_encoders.cpp named_params.cpp generator_runtime.cpp)
target_include_directories(t2m_gemv PUBLIC ${PROJECT_SOURCE_DIR})
# The snippet decoder's and encoder's products are the runtime's own (panel_gemm.h): no BLAS.
target_link_libraries(t2m_gemv PUBLIC skeleton t2m_runtime PRIVATE safetensors)
target_compile_options(t2m_gemv PRIVATE -ffp-contract=off)

# The generation pipeline (generation.h, sampler.h, timeline.h) and the model bundle (bundle.h),
# torch-free on the runtime: `t2m sample`, the viewer and `t2m eval`'s motions come from here, and
# a process that only generates never loads libtorch. No FMA contraction (as t2m_gemv).
find_package(OpenSSL REQUIRED)
add_library(t2m_infer STATIC net_config.cpp weight_names.cpp bundle.cpp caption_words.cpp generation.cpp sampler.cpp
            timeline.cpp)
target_include_directories(t2m_infer PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(t2m_infer PUBLIC skeleton safetensors t2m_runtime t2m_gemv t2m_text nlohmann_json::nlohmann_json
                      PRIVATE OpenSSL::Crypto)  # SHA-256 of bundle files (model/bundle.cpp)
target_compile_options(t2m_infer PRIVATE -ffp-contract=off)

find_package(Torch REQUIRED)

# Sources of the torch library; each unit adds its own line.
set(T2M_MODEL_SOURCES
  safetensors_torch.cpp
  nets.cpp
  t2m_nets.cpp
  metrics.cpp
  eval_table.cpp
  bundle_metrics.cpp
  bundle_weights.cpp
  library_info.cpp
)

if(T2M_MODEL_SOURCES)
  add_library(model STATIC ${T2M_MODEL_SOURCES})
  target_include_directories(model PUBLIC ${PROJECT_SOURCE_DIR})
  # Torch headers stay out of public headers; only model/*.cpp include them.
  target_link_libraries(model PUBLIC skeleton nlohmann_json::nlohmann_json PRIVATE ${TORCH_LIBRARIES})
  target_precompile_headers(model PRIVATE <torch/torch.h>)
  # The torch-free units of the library skip the torch header: it would triple their compile time.
  set_source_files_properties(bundle_metrics.cpp eval_table.cpp library_info.cpp PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
  # The torch modules (the reference and training) over the torch-free pipeline and runtime.
  target_link_libraries(model PUBLIC t2m_infer)
endif()

# `t2m train`: the four training stages (trainer.h) on the torch-free data handling. Its own library,
# so that the networks build without it.
if(TARGET model AND TARGET t2m_train_data AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/trainer.cpp)
  add_library(t2m_trainer STATIC trainer.cpp train_config.cpp)
  target_include_directories(t2m_trainer PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(t2m_trainer PUBLIC model t2m_train_data PRIVATE ${TORCH_LIBRARIES} nlohmann_json::nlohmann_json)
  target_precompile_headers(t2m_trainer REUSE_FROM model)
  set_source_files_properties(train_config.cpp PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
endif()

# `t2m eval`: the official evaluation protocol (evaluation.h) on the torch-free test-set handling.
if(TARGET model AND TARGET t2m_train_data AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/evaluation.cpp)
  add_library(t2m_evaluation STATIC evaluation.cpp)
  target_include_directories(t2m_evaluation PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(t2m_evaluation PUBLIC model t2m_train_data PRIVATE ${TORCH_LIBRARIES})
  target_precompile_headers(t2m_evaluation REUSE_FROM model)
endif()
