#include "dem/huge_page_array.hpp"

#include <cstdint>
#include <cstdlib>

#if defined(__linux__)
#include <malloc.h>
#include <sys/mman.h>
#endif

namespace granary::dem::huge_pages {

namespace {
constexpr std::size_t kHugePage = std::size_t{2} << 20;
// Arrays from 128 KB (glibc's default mmap threshold) up get their own mapping, in 4 KB pages
// below one huge page, so that freeing one gives its pages back. From the heap they would grow it
// for good: a shrinking array (the histories of a draining silo) finds no hole that large among the
// particle arrays' old copies, and the heap grows by the difference.
constexpr std::size_t kThreshold = std::size_t{128} << 10;
constexpr std::size_t kPage = 4096;

#if defined(__GLIBC__)
// The same rule for every other array (std::vector's): glibc raises its mmap threshold to the size
// of each mapped block that is freed (up to 32 MB), after which blocks up to that size come from
// the heap, and a freed one (a particle array outgrown during the fill, a rebuild's temporary)
// leaves a hole there that stays resident, more or less from one run to the next (the order of
// the threads' frees decides). Set once, the threshold stays at 128 KB.
[[maybe_unused]] const bool mmap_threshold_pinned = mallopt(M_MMAP_THRESHOLD, static_cast<int>(kThreshold)) == 1;
// And one heap for all threads: glibc gives each thread that allocates an arena of its own, whose
// touched pages and free chunks stay resident, some 170 KB a thread (DR 3 flowing bed, 16 threads:
// 37.3 MB against 34.8 MB in one arena). The threads allocate only at rebuilds (their share of the
// pair lists), so sharing the heap's lock costs nothing measurable.
[[maybe_unused]] const bool one_arena = mallopt(M_ARENA_MAX, 1) == 1;
#endif

// Only whole 2 MB extents become huge pages. The last, partial one is rounded up to a whole one
// only when that adds at most 1/16 to the array: rounded up, it would be resident as a whole
// (a 3 MB array would hold 4 MB), which costs more memory per particle than the page faults it
// saves.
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
    madvise(p, length, MADV_HUGEPAGE);  // advice only: without THP the pages are 4 KB
#if defined(MADV_POPULATE_WRITE)
    // All pages at once, in one call, rather than a fault at the first touch of each: the 4 KB
    // pages of the tail cost ~1 us each so, against a fault's 12 us. (Advice too: kernels before
    // 5.14 refuse it, and the pages are then faulted in at first touch.)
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
