# fuzz/: one libFuzzer target per parser, each calling the entry point the program itself uses.
# Configure with clang:  CC=clang CXX=clang++ cmake -S . -B build-fuzz -G Ninja -DT2M_FUZZ=ON
#   -DT2M_BUILD_MODEL=OFF -DT2M_BUILD_RENDER=OFF -DT2M_BUILD_APP=OFF -DT2M_BUILD_TESTS=OFF -DT2M_BUILD_BENCH=OFF
# (the top-level T2M_FUZZ block instruments every library; scripts/fuzz.sh runs the targets).
# Everything here is torch-free: the torch-free parts of model/ are built from their sources when
# T2M_BUILD_MODEL is off, so a fuzz build never needs libtorch.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "T2M_FUZZ needs clang (libFuzzer): configure with CC=clang CXX=clang++")
endif()

if(NOT TARGET t2m_text)
  add_subdirectory(${PROJECT_SOURCE_DIR}/model/text ${CMAKE_CURRENT_BINARY_DIR}/model_text)
endif()
if(NOT TARGET t2m_dataset)
  add_subdirectory(${PROJECT_SOURCE_DIR}/model/dataset ${CMAKE_CURRENT_BINARY_DIR}/model_dataset)
endif()
if(NOT TARGET safetensors)
  add_library(safetensors STATIC ${PROJECT_SOURCE_DIR}/model/safetensors.cpp)
  target_include_directories(safetensors PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(safetensors PUBLIC skeleton PRIVATE nlohmann_json::nlohmann_json)
endif()
# The runtime's thread pool alone (check_bundle hashes the files beside its other checks on it;
# the rest of model/runtime/ names CPU features clang 14's __builtin_cpu_supports does not know).
find_package(Threads REQUIRED)
add_library(t2m_fuzz_pool STATIC ${PROJECT_SOURCE_DIR}/model/runtime/thread_pool.cpp)
target_include_directories(t2m_fuzz_pool PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(t2m_fuzz_pool PUBLIC skeleton Threads::Threads)
# bundle.json's parser lives in model/bundle.cpp, which is torch-free, and so is the table of the
# weights it checks (model/weight_names.cpp); built here on their own for the bundle_json target.
find_package(OpenSSL REQUIRED)
add_library(t2m_fuzz_bundle STATIC ${PROJECT_SOURCE_DIR}/model/bundle.cpp ${PROJECT_SOURCE_DIR}/model/net_config.cpp
                                     ${PROJECT_SOURCE_DIR}/model/caption_words.cpp
                                     ${PROJECT_SOURCE_DIR}/model/weight_names.cpp)
target_include_directories(t2m_fuzz_bundle PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(t2m_fuzz_bundle PUBLIC safetensors skeleton t2m_fuzz_pool nlohmann_json::nlohmann_json OpenSSL::Crypto)

# t2m_add_fuzzer(<name> LIBS ...): executable fuzz_<name> from <name>_fuzz.cpp; its seed corpus is
# fuzz/corpus/<name>/.
set(T2M_FUZZ_TARGETS "" CACHE INTERNAL "")
function(t2m_add_fuzzer name)
  cmake_parse_arguments(F "" "" "LIBS" ${ARGN})
  add_executable(fuzz_${name} ${name}_fuzz.cpp)
  target_link_libraries(fuzz_${name} PRIVATE ${F_LIBS})
  target_include_directories(fuzz_${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(fuzz_${name} PRIVATE T2M_SHARED_DIR="${T2M_SHARED_DIR}")
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  set(T2M_FUZZ_TARGETS ${T2M_FUZZ_TARGETS} fuzz_${name} CACHE INTERNAL "")
endfunction()

t2m_add_fuzzer(npy LIBS skeleton)
t2m_add_fuzzer(bvh LIBS skeleton)
t2m_add_fuzzer(bvh_gzip LIBS skeleton ZLIB::ZLIB)
t2m_add_fuzzer(gltf LIBS skeleton)
t2m_add_fuzzer(safetensors LIBS safetensors)
t2m_add_fuzzer(bundle_json LIBS t2m_fuzz_bundle)
t2m_add_fuzzer(text_line LIBS t2m_dataset)
t2m_add_fuzzer(tokenizer LIBS t2m_text)
t2m_add_fuzzer(glove LIBS t2m_text)
t2m_add_fuzzer(prompt_file LIBS t2m_text)
t2m_add_fuzzer(label_json LIBS t2m_dataset)
t2m_add_fuzzer(label_cfg LIBS t2m_dataset)
t2m_add_fuzzer(label_table LIBS t2m_dataset)

add_custom_target(fuzzers DEPENDS ${T2M_FUZZ_TARGETS})
