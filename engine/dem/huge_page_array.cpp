#include "dem/huge_page_array.hpp"

#include <cstdint>
#include <cstdlib>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace granary::dem::huge_pages {

namespace {
constexpr std::size_t kHugePage = std::size_t{2} << 20;
// Arrays from 128 KB (glibc's default mmap threshold) up get their own mapping, in 4 KB pages
// below one huge page, so that freeing one gives its pages back. From the heap, as arrays under
// 2 MB used to come, they grew it for good: the carried-over histories of the draining `perf`
// silo drop under 2 MB 0.47 s into the discharge, found no hole that large in the heap (its free
// blocks are the particle arrays' old copies, 0.25-0.76 MB each), and the heap grew by 1.5 MB,
// which raised the peak RSS of a 0.5 s run from 30.9 to 31.6 MB, over the 1 KB per particle of
// issue 5.
constexpr std::size_t kThreshold = std::size_t{128} << 10;
constexpr std::size_t kPage = 4096;

// Only whole 2 MB extents become huge pages. The last, partial one is rounded up to a whole one
// only when that adds at most 1/16 to the array: rounded up, it would be resident as a whole.
// The 3 MB kinematics array of 31 755 particles, say, keeps its last 1 MB in 4 KB pages: rounded
// up, the peak RSS of the `perf` bench case (2 threads, 0.1 s of discharge) rose from 0.96 to
// 1.01 KB per particle (30 612 to 32 004 KB), above the 1 KB budget of issue 5, for page faults
// down from 148 k to 9 k (495 k with 4 KB pages only).
std::size_t mapped_length(std::size_t bytes) {
    const std::size_t whole = (bytes + kHugePage - 1) & ~(kHugePage - 1);
    return whole - bytes <= bytes / 16 ? whole : (bytes + kPage - 1) & ~(kPage - 1);
}

void* heap_allocate(std::size_t bytes) {
    if (void* p = std::malloc(bytes)) return p;
    throw std::bad_alloc();
}
}  // namespace

#if defined(__linux__)
void* allocate(std::size_t bytes) {
    if (bytes < kThreshold) return heap_allocate(bytes);
    // Over-map by one huge page, then unmap the slack on both sides: the array starts on a 2 MB
    // boundary, and its mapping is exactly its own pages (release() unmaps the same extent).
    const std::size_t length = mapped_length(bytes);
    const std::size_t mapped = length + kHugePage;
    void* raw = mmap(nullptr, mapped, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (raw == MAP_FAILED) throw std::bad_alloc();
    const auto begin = reinterpret_cast<std::uintptr_t>(raw);
    const std::uintptr_t aligned = (begin + kHugePage - 1) & ~(kHugePage - 1);
    const std::uintptr_t end = aligned + length;
    if (aligned > begin) munmap(raw, aligned - begin);
    if (begin + mapped > end) munmap(reinterpret_cast<void*>(end), begin + mapped - end);
    void* p = reinterpret_cast<void*>(aligned);
    madvise(p, length, MADV_HUGEPAGE);  // advice only: without THP the pages are 4 KB, as before
#if defined(MADV_POPULATE_WRITE)
    // All pages at once, in one call, rather than a fault at the first touch of each: the 4 KB
    // pages of the tail cost ~1 us each so, against a fault's 12 us. (Advice too: kernels before
    // 5.14 refuse it, and the pages are then faulted in as before.)
    madvise(p, length, MADV_POPULATE_WRITE);
#endif
    return p;
}

void release(void* p, std::size_t bytes) noexcept {
    if (bytes < kThreshold) return std::free(p);
    munmap(p, mapped_length(bytes));
}
#else
void* allocate(std::size_t bytes) { return heap_allocate(bytes); }
void release(void* p, std::size_t) noexcept { std::free(p); }
#endif

}  // namespace granary::dem::huge_pages
