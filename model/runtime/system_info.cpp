#include "model/runtime/system_info.h"

#include <dlfcn.h>

#include <fstream>

namespace t2m::runtime {

std::string cpu_model() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("model name", 0) == 0) {
      const auto colon = line.find(':');
      if (colon != std::string::npos) {
        const auto start = line.find_first_not_of(' ', colon + 1);
        return start == std::string::npos ? "unknown" : line.substr(start);
      }
    }
  return "unknown";
}

std::vector<std::string> cpu_features() {
  std::vector<std::string> out;
#if defined(__x86_64__) || defined(__i386__)
  __builtin_cpu_init();
#define T2M_FEATURE(name) \
  if (__builtin_cpu_supports(name)) out.push_back(name);
  T2M_FEATURE("sse4.2")
  T2M_FEATURE("avx")
  T2M_FEATURE("avx2")
  T2M_FEATURE("fma")
  T2M_FEATURE("f16c")
  T2M_FEATURE("avxvnni")
  T2M_FEATURE("avx512f")
  T2M_FEATURE("avx512bw")
  T2M_FEATURE("avx512vl")
  T2M_FEATURE("avx512dq")
  T2M_FEATURE("avx512vnni")
  T2M_FEATURE("avx512bf16")
#undef T2M_FEATURE
#endif
  return out;
}

namespace {
template <typename F>
F symbol(const char* name) {
  return reinterpret_cast<F>(dlsym(RTLD_DEFAULT, name));
}
}  // namespace

std::string blas_config() {
  static const auto get = symbol<char* (*)()>("openblas_get_config");
  return get != nullptr && get() != nullptr ? std::string(get()) : std::string();
}

void set_blas_threads(int threads) {
  static const auto set = symbol<void (*)(int)>("openblas_set_num_threads");
  if (set != nullptr && threads > 0) set(threads);
}

int blas_threads() {
  static const auto get = symbol<int (*)()>("openblas_get_num_threads");
  return get != nullptr ? get() : 0;
}

}  // namespace t2m::runtime
