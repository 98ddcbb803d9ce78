// The barrier of System::run's parallel region: no thread passes a wait() before all have
// reached it, round after round, and what each wrote before is seen by all after.
#include <gtest/gtest.h>

#include <atomic>
#include <thread>
#include <vector>

#include "dem/yielding_barrier.hpp"

namespace granary::dem {
namespace {

TEST(YieldingBarrier, NoThreadPassesARoundBeforeAllHaveWrittenTheirShare) {
    constexpr int kThreads = 3, kRounds = 2000;
    YieldingBarrier barrier;
    barrier.reset(kThreads);
    std::vector<int> written(kThreads, -1);  // plain ints: the barrier orders them
    std::atomic<int> mismatches{0};
    std::vector<std::thread> team;
    for (int t = 0; t < kThreads; ++t)
        team.emplace_back([&, t] {
            for (int round = 0; round < kRounds; ++round) {
                written[t] = round;
                barrier.wait();
                for (int other = 0; other < kThreads; ++other)
                    if (written[other] != round) mismatches.fetch_add(1);
                barrier.wait();  // nobody writes the next round before all have read this one
            }
        });
    for (std::thread& t : team) t.join();
    EXPECT_EQ(mismatches.load(), 0);
}

}  // namespace
}  // namespace granary::dem
