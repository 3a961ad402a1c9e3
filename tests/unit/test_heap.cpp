// The heap policy of src/core/heap.hpp: after keep_freed_memory_in_the_heap(), a block of the
// size of a 1e6-particle step's arrays, freed and allocated again, comes back without the
// kernel faulting its pages in anew. glibc alone maps such a block afresh each time (above
// its 32 MB mmap threshold) and faults in every page of it again.
#include <gtest/gtest.h>
#include <sys/resource.h>

#include <cstddef>
#include <cstring>
#include <memory>

#include "core/heap.hpp"

namespace {

long minor_faults() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_minflt;
}

// Minor page faults while a fresh block of `bytes` is written, once it was allocated, written
// and freed before.
long faults_of_second_block(std::size_t bytes) {
  {
    std::unique_ptr<char[]> first(new char[bytes]);
    std::memset(first.get(), 1, bytes);
  }
  const long before = minor_faults();
  std::unique_ptr<char[]> second(new char[bytes]);
  std::memset(second.get(), 2, bytes);
  const long faults = minor_faults() - before;
  EXPECT_EQ(second[bytes - 1], 2);
  return faults;
}

TEST(Heap, FreedBlocksServeTheNextAllocationWithoutPageFaults) {
#if defined(__GLIBC__)
  constexpr std::size_t kBytes = std::size_t{64} << 20;  // 64 MB: 16384 pages of 4 kB
  const long without = faults_of_second_block(kBytes);
  gcturb::keep_freed_memory_in_the_heap();
  faults_of_second_block(kBytes);  // the first block in the heap grows it once
  const long with = faults_of_second_block(kBytes);
  std::printf("  minor faults writing a fresh 64 MB block: %ld by default, %ld with the heap kept\n", without, with);
  EXPECT_GT(without, 10000) << "glibc's default no longer maps a 64 MB block afresh: the test says nothing";
  EXPECT_LT(with, 100);
#else
  GTEST_SKIP() << "not glibc";
#endif
}

}  // namespace
