#include "model/runtime/huge_pages.h"

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#if defined(__GLIBC__)
#include <malloc.h>
#endif
#include <sys/mman.h>
#include <sys/resource.h>

namespace t2m::runtime {

bool heap_on_huge_pages(std::size_t reserve) {
#if defined(__GLIBC__) && defined(MADV_HUGEPAGE)
  // Under a limit on address space or data (ulimit -v, -d: clusters set them) the reserve would
  // take room the model's own mappings need: nothing then.
  for (int resource : {RLIMIT_AS, RLIMIT_DATA}) {
    rlimit limit{};
    if (::getrlimit(resource, &limit) != 0 || limit.rlim_cur != RLIM_INFINITY) return false;
  }
  // Blocks below 64 MB from the heap; freed memory kept (a one-shot command exits soon).
  constexpr std::size_t kBlock = std::size_t{32} << 20;
  if (mallopt(M_MMAP_THRESHOLD, 64 << 20) != 1 || mallopt(M_TRIM_THRESHOLD, 1 << 30) != 1) return false;
  // Blocks taken together and freed grow the heap's mapping by `reserve` (kept: below the trim
  // threshold); the advice then covers it, and the heap's later growth stays inside it.
  std::vector<void*> blocks;
  for (std::size_t taken = 0; taken < reserve; taken += kBlock) blocks.push_back(std::malloc(kBlock));
  for (void* b : blocks) std::free(b);
  std::ifstream maps("/proc/self/maps");
  for (std::string line; std::getline(maps, line);) {
    if (line.find("[heap]") == std::string::npos) continue;
    unsigned long begin = 0, end = 0;
    if (std::sscanf(line.c_str(), "%lx-%lx", &begin, &end) != 2 || end <= begin) return false;
    return ::madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE) == 0;
  }
  return false;
#else
  (void)reserve;
  return false;
#endif
}

}  // namespace t2m::runtime
