#include "core/heap.hpp"

#include <limits>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace gcturb {

void keep_freed_memory_in_the_heap() {
#if defined(__GLIBC__)
  mallopt(M_MMAP_MAX, 0);  // every block from the heap
  mallopt(M_TRIM_THRESHOLD, std::numeric_limits<int>::max());  // its top kept (below 2 GB free at the top)
#endif
}

}  // namespace gcturb
