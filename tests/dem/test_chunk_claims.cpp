#include "dem/chunk_claims.hpp"

#include <atomic>
#include <cstdint>
#include <vector>

#include <gtest/gtest.h>
#include <omp.h>

namespace granary::dem {
namespace {

// Every particle is visited exactly once, whatever the thread count and the starting points,
// including a last chunk that is not full.
TEST(ChunkClaims, EveryParticleIsDoneExactlyOnce) {
    for (int threads : {1, 2, 4})
        for (std::int64_t n : {std::int64_t{0}, std::int64_t{1}, std::int64_t{1000}, std::int64_t{10'007}}) {
            ChunkClaims claims;
            claims.reset(n, 64);
            std::vector<std::atomic<int>> visits(static_cast<std::size_t>(n));
#pragma omp parallel num_threads(threads)
            {
                const std::int64_t start = n * omp_get_thread_num() / omp_get_num_threads();
                claims.run(start, [](std::int64_t, std::int64_t) { return true; },
                           [&](std::int64_t begin, std::int64_t end) {
                               for (std::int64_t i = begin; i < end; ++i) visits[i].fetch_add(1);
                           });
            }
            for (std::int64_t i = 0; i < n; ++i) ASSERT_EQ(visits[i].load(), 1) << "threads " << threads << " n " << n << " i " << i;
        }
}

// A chunk that is not ready is left for later: here the upper half becomes ready only when the
// thread that starts there has finished the lower half's chunks. It must not deadlock, and no
// chunk of the upper half may be done before it is ready.
TEST(ChunkClaims, WaitsForAChunkToBeReady) {
    const std::int64_t n = 4096;
    ChunkClaims claims;
    claims.reset(n, 128);
    std::atomic<int> lower_done{0};
    std::atomic<bool> upper_early{false};
    std::atomic<int> done{0};
#pragma omp parallel num_threads(2)
    {
        claims.run(omp_get_thread_num() == 0 ? n / 2 : 0,
                   [&](std::int64_t begin, std::int64_t) { return begin < n / 2 || lower_done.load() == 16; },
                   [&](std::int64_t begin, std::int64_t end) {
                       if (begin >= n / 2 && lower_done.load() != 16) upper_early = true;
                       if (begin < n / 2) lower_done.fetch_add(1);
                       done.fetch_add(static_cast<int>(end - begin));
                   });
    }
    EXPECT_FALSE(upper_early.load());
    EXPECT_EQ(done.load(), n);
}

// Reused with fewer chunks than before, and again with more: the claims are reset each time.
TEST(ChunkClaims, CanBeResetToAnyCount) {
    ChunkClaims claims;
    for (std::int64_t n : {std::int64_t{5000}, std::int64_t{100}, std::int64_t{20'000}}) {
        claims.reset(n, 256);
        std::int64_t sum = 0;
        claims.run(n - 1, [](std::int64_t, std::int64_t) { return true; },
                   [&](std::int64_t begin, std::int64_t end) { sum += end - begin; });
        EXPECT_EQ(sum, n);
    }
}

}  // namespace
}  // namespace granary::dem
