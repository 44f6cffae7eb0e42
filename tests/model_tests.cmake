# Tests of model/ (safetensors is torch-free; the network tests link libtorch).
t2m_add_test(safetensors_test SOURCES safetensors_test.cpp LIBS safetensors)
t2m_add_test(batched_gemv_test SOURCES batched_gemv_test.cpp LIBS t2m_gemv safetensors)
t2m_add_test(panel_gemm_test SOURCES panel_gemm_test.cpp LIBS t2m_gemv)
t2m_add_test(linear_rows_test SOURCES linear_rows_test.cpp LIBS t2m_gemv)
# The generation pipeline linked without libtorch (t2m_infer: what t2m sample and the viewer run).
t2m_add_test(generation_torch_free_test SOURCES generation_torch_free_test.cpp LIBS t2m_infer)
# The inference runtime's thread pool, linked without libtorch (model/runtime is torch-free).
t2m_add_test(thread_pool_test SOURCES thread_pool_test.cpp LIBS t2m_runtime)
t2m_add_test(huge_pages_test SOURCES huge_pages_test.cpp LIBS t2m_runtime)
# The runtime's header-only exp, sigmoid and tanh (model/vector_math.h; t2m_gemv for the include path).
t2m_add_test(vector_math_test SOURCES vector_math_test.cpp LIBS t2m_gemv)
# The step loop's GRU update on every kernel path (model/gru_gates.h).
t2m_add_test(gru_gates_test SOURCES gru_gates_test.cpp LIBS t2m_gemv)
# The step loop's LayerNorm + LeakyReLU on every kernel path (model/row_norm.h).
t2m_add_test(row_norm_test SOURCES row_norm_test.cpp LIBS t2m_gemv)
t2m_add_test(metrics_test SOURCES metrics_test.cpp LIBS model safetensors)
t2m_add_test(eval_table_test SOURCES eval_table_test.cpp LIBS model)
# The dataset builder (torch-free).
t2m_add_test(dataset_captions_test SOURCES dataset_captions_test.cpp LIBS t2m_dataset)
t2m_add_test(dataset_build_test SOURCES dataset_build_test.cpp LIBS t2m_dataset)
# The text front end (torch-free).
t2m_add_test(tokenizer_test SOURCES tokenizer_test.cpp LIBS t2m_text)
t2m_add_test(word_vectors_test SOURCES word_vectors_test.cpp LIBS t2m_text)
t2m_add_test(word_vectorizer_test SOURCES word_vectorizer_test.cpp LIBS t2m_text)
t2m_add_test(retrofit_test SOURCES retrofit_test.cpp LIBS t2m_text)
# Torch's imported targets are directory-scoped: find it here for the torch-including programs.
find_package(Torch REQUIRED)
t2m_add_test(nets_test SOURCES nets_test.cpp LIBS model ${TORCH_LIBRARIES})
t2m_add_test(snippet_decoder_test SOURCES snippet_decoder_test.cpp LIBS model ${TORCH_LIBRARIES})
t2m_add_test(bigru_test SOURCES bigru_test.cpp LIBS model ${TORCH_LIBRARIES})
t2m_add_test(text_gru_encoder_test SOURCES text_gru_encoder_test.cpp LIBS model ${TORCH_LIBRARIES})
t2m_add_test(length_estimator_test SOURCES length_estimator_test.cpp LIBS model ${TORCH_LIBRARIES})
t2m_add_test(snippet_encoder_test SOURCES snippet_encoder_test.cpp LIBS model ${TORCH_LIBRARIES})
t2m_add_test(matching_encoders_test SOURCES matching_encoders_test.cpp LIBS model ${TORCH_LIBRARIES})
# The torch-free reproduction of libtorch's CPU generator (randn, multinomial) against libtorch itself.
t2m_add_test(torch_random_test SOURCES torch_random_test.cpp LIBS t2m_runtime ${TORCH_LIBRARIES})
# Training: the torch-free data handling, and the stages (libtorch).
if(TARGET t2m_train_data)
  t2m_add_test(train_data_test SOURCES train_data_test.cpp LIBS t2m_train_data)
endif()
if(TARGET t2m_trainer)
  t2m_add_test(trainer_test SOURCES trainer_test.cpp LIBS t2m_trainer model ${TORCH_LIBRARIES})
endif()
# End to end: a model trained for a few steps -> Sampler -> features -> joints -> BVH -> parsed back.
if(TARGET t2m_trainer)
  t2m_add_test(sample_pipeline_test SOURCES sample_pipeline_test.cpp LIBS t2m_trainer model)
endif()
# Model bundles and sampling (model/bundle.h, model/sampler.h are torch-free headers).
t2m_add_test(bundle_test SOURCES bundle_test.cpp LIBS model)
if(TARGET t2m_train_data)
  t2m_add_test(caption_words_test SOURCES caption_words_test.cpp LIBS model t2m_train_data)
endif()
t2m_add_test(bundle_metrics_test SOURCES bundle_metrics_test.cpp LIBS model)
t2m_add_test(sampler_test SOURCES sampler_test.cpp LIBS model)
# tools/convert_official.py on checkpoints written in the official layout (needs /usr/bin/python3 with
# numpy and torch; skipped, exit 77, without them). With the t2m executable it also runs `t2m bundle check`.
if(EXISTS /usr/bin/python3)
  add_test(NAME convert_official_test
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/convert_official_test.py
                   $<$<TARGET_EXISTS:t2m>:$<TARGET_FILE:t2m>>)
  set_tests_properties(convert_official_test PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
endif()
# The evaluation protocol (libtorch) on a tiny synthetic dataset and a random small bundle.
if(TARGET t2m_evaluation)
  t2m_add_test(evaluation_test SOURCES evaluation_test.cpp LIBS t2m_evaluation model ${TORCH_LIBRARIES})
endif()
