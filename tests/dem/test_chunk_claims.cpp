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
                claims.take_ready(start, [](std::int64_t, std::int64_t) { return true; },
                           [&](std::int64_t begin, std::int64_t end) {
                               for (std::int64_t i = begin; i < end; ++i) visits[i].fetch_add(1);
                           });
            }
            for (std::int64_t i = 0; i < n; ++i) ASSERT_EQ(visits[i].load(), 1) << "threads " << threads << " n " << n << " i " << i;
        }
}

// A chunk that is not ready is left, not waited for: the call returns once nothing ready is
// left, and a later call takes the rest. No chunk is done before it is ready, none twice.
TEST(ChunkClaims, LeavesChunksThatAreNotReadyForALaterCall) {
    const std::int64_t n = 4096;
    ChunkClaims claims;
    claims.reset(n, 128);
    std::vector<int> visits(n, 0);
    auto count = [&](std::int64_t begin, std::int64_t end) {
        for (std::int64_t i = begin; i < end; ++i) ++visits[i];
    };
    claims.take_ready(n / 2, [&](std::int64_t begin, std::int64_t) { return begin < n / 2; }, count);
    for (std::int64_t i = 0; i < n; ++i) ASSERT_EQ(visits[i], i < n / 2 ? 1 : 0) << i;
    claims.take_ready(0, [](std::int64_t, std::int64_t) { return true; }, count);
    for (std::int64_t i = 0; i < n; ++i) ASSERT_EQ(visits[i], 1) << i;
}

// Two threads, the second making the upper half ready only once it has done chunks of its own:
// whatever the interleaving, the first call of each thread does ready chunks only, and with a
// second call after a barrier every chunk is done exactly once.
TEST(ChunkClaims, ReadinessSetByAnotherThreadIsHonoured) {
    const std::int64_t n = 8192;
    ChunkClaims claims;
    claims.reset(n, 128);
    std::vector<std::atomic<int>> visits(static_cast<std::size_t>(n));
    std::atomic<bool> upper_ready{false}, upper_early{false};
#pragma omp parallel num_threads(2)
    {
        const bool second = omp_get_thread_num() == 1;
        claims.take_ready(second ? 0 : n / 2,
                          [&](std::int64_t begin, std::int64_t) { return begin < n / 2 || upper_ready.load(); },
                          [&](std::int64_t begin, std::int64_t end) {
                              if (begin >= n / 2 && !upper_ready.load()) upper_early = true;
                              for (std::int64_t i = begin; i < end; ++i) visits[i].fetch_add(1);
                              if (second) upper_ready = true;
                          });
#pragma omp barrier
        claims.take_ready(0, [](std::int64_t, std::int64_t) { return true; },
                          [&](std::int64_t begin, std::int64_t end) {
                              for (std::int64_t i = begin; i < end; ++i) visits[i].fetch_add(1);
                          });
    }
    EXPECT_FALSE(upper_early.load());
    for (std::int64_t i = 0; i < n; ++i) ASSERT_EQ(visits[i].load(), 1) << i;
}

// Reused with fewer chunks than before, and again with more: the claims are reset each time.
TEST(ChunkClaims, CanBeResetToAnyCount) {
    ChunkClaims claims;
    for (std::int64_t n : {std::int64_t{5000}, std::int64_t{100}, std::int64_t{20'000}}) {
        claims.reset(n, 256);
        std::int64_t sum = 0;
        claims.take_ready(n - 1, [](std::int64_t, std::int64_t) { return true; },
                   [&](std::int64_t begin, std::int64_t end) { sum += end - begin; });
        EXPECT_EQ(sum, n);
    }
}

}  // namespace
}  // namespace granary::dem
