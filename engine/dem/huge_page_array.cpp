#include "dem/huge_page_array.hpp"

#include <cstdint>
#include <cstdlib>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace granary::dem::huge_pages {

namespace {
constexpr std::size_t kHugePage = std::size_t{2} << 20;
// Below one huge page nothing could be gained: the heap serves it (and reuses freed blocks).
constexpr std::size_t kThreshold = kHugePage;

// Only whole 2 MB extents become huge pages, so the mapping is rounded up to whole ones: the
// last extent, touched at all, is then resident as a whole (less than 2 MB more per array, and
// the two users, kinematics and carried-over histories, are never allocated at the same time).
// Measured on the `perf` bench case (0.02 s of discharge, 1 thread; with the pair arrays'
// headroom of neighbor_list.cpp): page faults 100 651 -> 14 875, peak RSS 30.97 -> 31.16 MB. Left as 4 KB pages, the 1 MB tail of the 3 MB kinematics
// array alone faulted 250 times per rebuild.
std::size_t mapped_length(std::size_t bytes) { return (bytes + kHugePage - 1) & ~(kHugePage - 1); }
}  // namespace

#if defined(__linux__)
void* allocate(std::size_t bytes) {
    if (bytes < kThreshold) {
        if (void* p = std::malloc(bytes)) return p;
        throw std::bad_alloc();
    }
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
    return p;
}

void release(void* p, std::size_t bytes) noexcept {
    if (bytes < kThreshold) return std::free(p);
    munmap(p, mapped_length(bytes));
}
#else
void* allocate(std::size_t bytes) {
    if (void* p = std::malloc(bytes)) return p;
    throw std::bad_alloc();
}
void release(void* p, std::size_t) noexcept { std::free(p); }
#endif

}  // namespace granary::dem::huge_pages
