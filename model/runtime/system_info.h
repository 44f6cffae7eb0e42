// What the machine and the libraries loaded at run time offer, torch-free: the CPU's name and the
// features the kernels look for, and OpenBLAS (when the process has it, through dlsym: libtorch
// links it, the runtime itself does not), for `t2m info` and for the one thread-count setter.
#pragma once

#include <string>
#include <vector>

namespace t2m::runtime {

// "AMD EPYC ..." from /proc/cpuinfo ("unknown" where absent).
std::string cpu_model();
// The features the kernel paths use, those this CPU has, in a fixed order: sse4.2 avx avx2 fma
// f16c avx512f avx512bw avx512vl avx512dq avx512vnni avx512bf16 (x86; empty elsewhere).
std::vector<std::string> cpu_features();

// OpenBLAS in this process: its openblas_get_config() ("OpenBLAS 0.3.21 DYNAMIC_ARCH ...") or ""
// when the process has no OpenBLAS.
std::string blas_config();
// OpenBLAS's own pool: sets its thread count (nothing without OpenBLAS); its count, 0 without it.
void set_blas_threads(int threads);
int blas_threads();

}  // namespace t2m::runtime
