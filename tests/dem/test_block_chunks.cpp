#include "dem/block_chunks.hpp"

#include <atomic>
#include <cstdint>
#include <vector>

#include <gtest/gtest.h>
#include <omp.h>

namespace granary::dem {
namespace {

// Threads with blocks that cover the particles (boundaries not on chunk edges) do every particle
// exactly once between them, a last chunk that is not full included.
TEST(BlockChunks, BlocksThatCoverTheParticlesDoEachExactlyOnce) {
    for (int threads : {1, 2, 3})
        for (std::int64_t n : {std::int64_t{0}, std::int64_t{1}, std::int64_t{1000}, std::int64_t{10'007}}) {
            BlockChunks chunks;
            chunks.reset(n, 64);
            std::vector<std::atomic<int>> visits(static_cast<std::size_t>(n));
#pragma omp parallel num_threads(threads)
            {
                const int t = omp_get_thread_num(), nt = omp_get_num_threads();
                EXPECT_FALSE(chunks.take_ready(n * t / nt, n * (t + 1) / nt, [](std::int64_t, std::int64_t) { return true; },
                                               [&](std::int64_t begin, std::int64_t end) {
                                                   for (std::int64_t i = begin; i < end; ++i) visits[i].fetch_add(1);
                                               }));
            }
            for (std::int64_t i = 0; i < n; ++i) ASSERT_EQ(visits[i].load(), 1) << "threads " << threads << " n " << n << " i " << i;
        }
}

// A thread does only the chunks that start in its block: the same particles in every pass.
TEST(BlockChunks, AThreadDoesOnlyTheChunksThatStartInItsBlock) {
    const std::int64_t n = 4096, chunk = 128, block_begin = 1000, block_end = 3000;
    BlockChunks chunks;
    chunks.reset(n, chunk);
    std::int64_t lowest = n, highest = 0;
    chunks.take_ready(block_begin, block_end, [](std::int64_t, std::int64_t) { return true; },
                      [&](std::int64_t begin, std::int64_t end) {
                          lowest = std::min(lowest, begin);
                          highest = std::max(highest, end);
                      });
    EXPECT_EQ(lowest, 1024);   // the chunk at 896 starts in the block below
    EXPECT_EQ(highest, 3072);  // the chunk at 2944 starts in this one
}

// Cut at the blocks' boundaries, the chunks give each thread exactly its block, in pieces of at
// most a chunk.
TEST(BlockChunks, ChunksCutAtTheBlockBoundariesGiveEachThreadExactlyItsBlock) {
    const std::int64_t n = 4096, chunk = 128;
    const std::vector<std::int64_t> cuts{1000, 3000};
    BlockChunks chunks;
    chunks.reset(n, chunk, cuts);
    const std::int64_t block_begin[] = {0, 1000, 3000}, block_end[] = {1000, 3000, n};
    for (int b = 0; b < 3; ++b) {
        std::int64_t lowest = n, highest = 0, done = 0, longest = 0;
        chunks.take_ready(block_begin[b], block_end[b], [](std::int64_t, std::int64_t) { return true; },
                          [&](std::int64_t begin, std::int64_t end) {
                              lowest = std::min(lowest, begin);
                              highest = std::max(highest, end);
                              done += end - begin;
                              longest = std::max(longest, end - begin);
                          });
        EXPECT_EQ(lowest, block_begin[b]) << b;
        EXPECT_EQ(highest, block_end[b]) << b;
        EXPECT_EQ(done, block_end[b] - block_begin[b]) << b;
        EXPECT_LE(longest, chunk) << b;
    }
}

// A chunk that is not ready is left, not waited for: the call says some are left, and a later
// call does them. No chunk is done before it is ready, none twice.
TEST(BlockChunks, LeavesChunksThatAreNotReadyForALaterCall) {
    const std::int64_t n = 4096;
    BlockChunks chunks;
    chunks.reset(n, 128);
    std::vector<int> visits(n, 0);
    auto count = [&](std::int64_t begin, std::int64_t end) {
        for (std::int64_t i = begin; i < end; ++i) ++visits[i];
    };
    EXPECT_TRUE(chunks.take_ready(0, n, [&](std::int64_t begin, std::int64_t) { return begin >= n / 2; }, count));
    for (std::int64_t i = 0; i < n; ++i) ASSERT_EQ(visits[i], i >= n / 2 ? 1 : 0) << i;
    EXPECT_FALSE(chunks.take_ready(0, n, [](std::int64_t, std::int64_t) { return true; }, count));
    for (std::int64_t i = 0; i < n; ++i) ASSERT_EQ(visits[i], 1) << i;
}

// Reused with fewer chunks than before, and again with more: reset each time.
TEST(BlockChunks, CanBeResetToAnyCount) {
    BlockChunks chunks;
    for (std::int64_t n : {std::int64_t{5000}, std::int64_t{100}, std::int64_t{20'000}}) {
        chunks.reset(n, 256);
        std::int64_t sum = 0;
        chunks.take_ready(0, n, [](std::int64_t, std::int64_t) { return true; },
                          [&](std::int64_t begin, std::int64_t end) { sum += end - begin; });
        EXPECT_EQ(sum, n);
    }
}

}  // namespace
}  // namespace granary::dem
