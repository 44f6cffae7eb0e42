// The main thread's heap on transparent huge pages, for the commands that load a model and exit.
// A 4 KB page's first touch is a fault, and a costly one in a VM: loading the bundled model (its
// float16 weights decoded to float32, then packed) made 23 k of them in `t2m sample -n 4`.
#pragma once

#include <cstddef>

namespace t2m::runtime {

// Keeps blocks below 64 MB in the main heap (glibc's mmap threshold) and what is freed there (its
// trim threshold: 1 GB), grows the heap by `reserve` bytes of address space up front and asks for
// huge pages over it (madvise MADV_HUGEPAGE; used only where THP is "always" or "madvise").
// Best effort: false, and nothing done, under a limit on address space or data (RLIMIT_AS,
// RLIMIT_DATA); false where the heap or the kernel did not take it. Call it early on the main
// thread, once; freed blocks then stay with the process until it exits, so not for long-running
// ones.
bool heap_on_huge_pages(std::size_t reserve);

}  // namespace t2m::runtime
