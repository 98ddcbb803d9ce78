// System::run keeps one parallel region over the steps between rebuilds, its threads meeting
// at yielding barriers, and drifts each step in the force pass before it; step() runs each pass
// in a region of its own. Both must do the same arithmetic in the same order, hooks included,
// on any number of threads.
#include <gtest/gtest.h>

#include <cstring>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <vector>

#include "contact_test_support.hpp"
#include "dem/system.hpp"

namespace granary::dem {
namespace {

std::unique_ptr<System> box_pour_on(int threads) {
    const test::BoxSpec box{.count = 400, .side = 0.04};
    SystemSettings s = test::box_settings();
    s.threads = threads;
    s.force_lanes = 2;
    s.adapt_threads = false;
    auto sys = test::make_box(s, box);
    return sys;
}

template <class T>
bool same_bytes(const std::vector<T>& a, const std::vector<T>& b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), sizeof(T) * a.size()) == 0;
}

struct StepRecorder : StepHook {
    long long before = 0, after = 0, chunk_particles = 0;
    double last_time_seen = -1.0;
    bool clock_advanced_before_each_after_drift = true;
    std::mutex mutex;
    void before_drift(System&) override { ++before; }
    void after_drift_chunk(const System&, std::int64_t begin, std::int64_t end) override {
        const std::lock_guard<std::mutex> lock(mutex);
        chunk_particles += end - begin;
    }
    void after_drift(System& s) override {
        ++after;
        clock_advanced_before_each_after_drift = clock_advanced_before_each_after_drift && s.time() > last_time_seen;
        last_time_seen = s.time();
    }
};

class RunTeamOnThreads : public ::testing::TestWithParam<int> {};

TEST_P(RunTeamOnThreads, RunGivesTheBitsAndHookCallsOfStepByStep) {
    constexpr long long kSteps = 3000;  // a pour: grains hit the floor, the walls and each other
    const auto by_run = box_pour_on(GetParam()), by_step = box_pour_on(GetParam());
    StepRecorder run_hooks, step_hooks;
    by_run->add_hook(&run_hooks);
    by_step->add_hook(&step_hooks);
    by_run->run(kSteps);
    for (long long s = 0; s < kSteps; ++s) by_step->step();

    ASSERT_GT(by_run->rebuild_count(), 10);  // many regions, each ended by a rebuild
    EXPECT_GT(by_run->contact_count(), 100);
    EXPECT_EQ(by_run->rebuild_count(), by_step->rebuild_count());
    EXPECT_TRUE(same_bytes(by_run->particles.position, by_step->particles.position));
    EXPECT_TRUE(same_bytes(by_run->particles.velocity, by_step->particles.velocity));
    EXPECT_TRUE(same_bytes(by_run->particles.angular_velocity, by_step->particles.angular_velocity));
    EXPECT_TRUE(same_bytes(by_run->neighbors().history, by_step->neighbors().history));
    EXPECT_EQ(by_run->step_count(), kSteps);
    EXPECT_EQ(by_run->time(), by_step->time());
    EXPECT_EQ(run_hooks.before, kSteps);
    EXPECT_EQ(run_hooks.after, kSteps);
    EXPECT_EQ(run_hooks.chunk_particles, step_hooks.chunk_particles);
    EXPECT_EQ(run_hooks.chunk_particles, kSteps * static_cast<long long>(by_run->particles.size()));
    EXPECT_TRUE(run_hooks.clock_advanced_before_each_after_drift);
}

INSTANTIATE_TEST_SUITE_P(OneAndTwo, RunTeamOnThreads, ::testing::Values(1, 2));

// A hook runs on one thread of the region; what it throws reaches run()'s caller (out of an
// OpenMP region it would end the program), and the steps before it stand.
struct ThrowsAtStep : StepHook {
    long long at;
    explicit ThrowsAtStep(long long step) : at(step) {}
    void after_drift(System& s) override {
        if (s.step_count() == at) throw std::runtime_error("hook failed at step " + std::to_string(at));
    }
};

TEST(RunTeam, AnExceptionFromAHookReachesTheCallerOfRun) {
    const auto sys = box_pour_on(2);
    ThrowsAtStep hook(500);
    sys->add_hook(&hook);
    EXPECT_THROW(
        {
            try {
                sys->run(1000);
            } catch (const std::runtime_error& e) {
                EXPECT_STREQ(e.what(), "hook failed at step 500");
                throw;
            }
        },
        std::runtime_error);
    EXPECT_EQ(sys->step_count(), 500);
}

}  // namespace
}  // namespace granary::dem
