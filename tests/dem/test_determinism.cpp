// Thread-count independence: with the same force_lanes, any number of threads gives
// bit-identical results (pair forces are summed per lane in a fixed order, lanes added in a
// fixed order).
#include <gtest/gtest.h>

#include <cstring>
#include <memory>
#include <vector>

#include "contact_test_support.hpp"
#include "dem/system.hpp"

namespace granary::dem {
namespace {

template <class T>
bool same_bytes(const std::vector<T>& a, const std::vector<T>& b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), sizeof(T) * a.size()) == 0;
}

std::unique_ptr<System> box_pour(int threads, int lanes, bool adapt_threads = false, bool speed_skins = false) {
    const test::BoxSpec box{.count = 400, .side = 0.04};
    SystemSettings s = test::box_settings();
    if (speed_skins) {
        s.skin_speed_time_s = 100 * s.time_step_s;
        s.skin_max_factor = 4.0;
    }
    s.threads = threads;
    s.force_lanes = lanes;
    s.adapt_threads = adapt_threads;
    auto sys = test::make_box(s, box);
    return sys;
}

std::unique_ptr<System> pour(int threads, int lanes, long long steps, bool adapt_threads = false, bool speed_skins = false) {
    auto sys = box_pour(threads, lanes, adapt_threads, speed_skins);
    sys->run(steps);
    return sys;
}

void expect_bit_identical(const System& a, const System& b) {
    ASSERT_EQ(a.particles.size(), b.particles.size());
    EXPECT_EQ(a.rebuild_count(), b.rebuild_count());
    EXPECT_TRUE(same_bytes(a.particles.id, b.particles.id));
    EXPECT_TRUE(same_bytes(a.particles.position, b.particles.position));
    EXPECT_TRUE(same_bytes(a.particles.velocity, b.particles.velocity));
    EXPECT_TRUE(same_bytes(a.particles.angular_velocity, b.particles.angular_velocity));
    EXPECT_TRUE(same_bytes(a.neighbors().history, b.neighbors().history));
}

// 4000 steps (0.08 s) of a pour: grains hit the floor, the walls and each other.
TEST(Determinism, TwoForceLanesGiveBitIdenticalResultsOnOneAndTwoThreads) {
    const auto one = pour(1, 2, 4000);
    const auto two = pour(2, 2, 4000);
    EXPECT_GT(one->contact_count(), 100);
    expect_bit_identical(*one, *two);
}

// Pairs change owner between builds (the faster grain owns): the histories carried over to
// the new owners are bucketed per thread, and must come out the same on any thread count.
TEST(Determinism, SpeedSkinsGiveBitIdenticalResultsOnOneAndTwoThreads) {
    const auto one = pour(1, 2, 4000, false, true);
    const auto two = pour(2, 2, 4000, false, true);
    const auto plain = pour(1, 2, 4000);
    EXPECT_GT(one->contact_count(), 100);
    EXPECT_LT(one->rebuild_count(), plain->rebuild_count()) << "fast grains force no rebuilds of their own";
    expect_bit_identical(*one, *two);
}

TEST(Determinism, ThreeForceLanesGiveBitIdenticalResultsOnOneAndTwoThreads) {
    const auto one = pour(1, 3, 1500);
    const auto two = pour(2, 3, 1500);
    expect_bit_identical(*one, *two);
}

// Switching the thread count of a running system changes nothing either.
TEST(Determinism, ChangingThreadsMidRunKeepsResultsBitIdentical) {
    const auto steady = pour(1, 2, 2000);
    const std::unique_ptr<System> box = box_pour(2, 2);
    System& switched = *box;
    switched.run(1000);
    switched.set_threads(1);
    switched.run(1000);
    expect_bit_identical(*steady, switched);
}

// A rebuild on fewer threads than the previous one: the pair list holds exactly the pairs of
// its CSR (a stale per-thread buffer of the previous build once got appended; it shifted the
// lane boundaries, which follow the pair count, and so the bits).
TEST(Determinism, ARebuildOnFewerThreadsKeepsThePairListExact) {
    const auto steady = pour(1, 2, 3000);
    const std::unique_ptr<System> box = box_pour(2, 2);
    System& switched = *box;
    switched.run(2500);
    switched.set_threads(1);
    const long long builds = switched.rebuild_count();
    switched.run(500);
    ASSERT_GT(switched.rebuild_count(), builds);
    EXPECT_EQ(switched.neighbors().pair_count(), static_cast<std::size_t>(switched.neighbors().first.back()));
    expect_bit_identical(*steady, switched);
}

// The thread governor (on by default) switches between 1 and 2 threads as it probes and chooses:
// whatever it chooses, the results stay those of one thread.
TEST(Determinism, AdaptiveThreadCountKeepsResultsBitIdentical) {
    const auto steady = pour(1, 2, 2000);
    const auto adaptive = pour(2, 2, 2000, true);
    expect_bit_identical(*steady, *adaptive);
}

}  // namespace
}  // namespace granary::dem
