// How the process's heap treats large blocks (docs/architecture.md, "Threads within a rank").
#pragma once

namespace gcturb {

// glibc serves a block above its mmap threshold (128 kB, rising with use to at most 32 MB)
// with a fresh mapping and gives it back to the kernel when it is freed, so an array that a
// step allocates anew is faulted in page by page at every step. This makes freed blocks stay
// in the heap for the next allocation (no mmap for malloc, no trimming of the heap's top):
// the arrays of one step are the arrays of the next. A no-op without glibc. Called first
// thing in main().
void keep_freed_memory_in_the_heap();

}  // namespace gcturb
