// heap_on_huge_pages: the main heap advised for transparent huge pages, blocks below 64 MB kept in
// it, and allocations working as before.
#include "model/runtime/huge_pages.h"

#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

namespace {

std::string thp_setting() {
  std::ifstream f("/sys/kernel/mm/transparent_hugepage/enabled");
  std::string s;
  std::getline(f, s);
  return s;
}

// The [heap] mapping of /proc/self/smaps: its size and VmFlags.
struct HeapMapping {
  bool found = false;
  std::uint64_t bytes = 0;
  std::string flags;
};
HeapMapping heap_mapping() {
  HeapMapping h;
  std::ifstream smaps("/proc/self/smaps");
  bool in_heap = false;
  for (std::string line; std::getline(smaps, line);) {
    unsigned long begin = 0, end = 0;
    if (std::sscanf(line.c_str(), "%lx-%lx ", &begin, &end) == 2 && line.find(':') > line.find('-')) {
      in_heap = line.find("[heap]") != std::string::npos;
      if (in_heap) {
        h.found = true;
        h.bytes = end - begin;
      }
    } else if (in_heap && line.rfind("VmFlags:", 0) == 0) {
      h.flags = line.substr(8) + " ";
    }
  }
  return h;
}

// Under `ulimit -v` (or -d) the reserve would take address space the model's mappings need: a
// child process with a limit gets false and an unchanged heap.
TEST(HeapOnHugePages, NothingUnderAnAddressSpaceLimit) {
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
  GTEST_SKIP() << "a sanitizer reserves address space far beyond any limit a test could set";
#endif
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    rlimit limit{};
    ::getrlimit(RLIMIT_AS, &limit);
    limit.rlim_cur = std::uint64_t{4} << 30;  // 4 GB: far above what the test uses
    if (::setrlimit(RLIMIT_AS, &limit) != 0) ::_exit(3);
    const std::uint64_t before = heap_mapping().bytes;
    const bool took = t2m::runtime::heap_on_huge_pages(std::size_t{96} << 20);
    ::_exit(took ? 1 : heap_mapping().bytes == before ? 0 : 2);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << "1: it reserved anyway; 2: the heap grew; 3: setrlimit failed";
}

TEST(HeapOnHugePages, TheHeapIsAdvisedAndAllocationsWork) {
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
  GTEST_SKIP() << "a sanitizer's allocator replaces glibc's heap";
#endif
  const std::string thp = thp_setting();
  if (thp.empty() || thp.find("[never]") != std::string::npos)
    GTEST_SKIP() << "transparent huge pages are off or absent here (" << thp << ")";
  constexpr std::size_t kReserve = std::size_t{96} << 20;
  ASSERT_TRUE(t2m::runtime::heap_on_huge_pages(kReserve));
  const HeapMapping h = heap_mapping();
  ASSERT_TRUE(h.found);
  EXPECT_GE(h.bytes, kReserve);
  EXPECT_NE(h.flags.find(" hg "), std::string::npos) << "VmFlags:" << h.flags;
  // Blocks of a few MB (a decoded weight) come from the advised heap now, and hold what is written.
  std::vector<std::vector<float>> blocks;
  for (int i = 0; i < 12; ++i) blocks.emplace_back(std::size_t{3} << 18, static_cast<float>(i));
  for (int i = 0; i < 12; ++i) {
    EXPECT_EQ(blocks[i].front(), static_cast<float>(i));
    EXPECT_EQ(blocks[i].back(), static_cast<float>(i));
  }
  const HeapMapping after = heap_mapping();
  EXPECT_EQ(after.bytes, h.bytes) << "the blocks grew the heap past the advised reserve";
}

}  // namespace
