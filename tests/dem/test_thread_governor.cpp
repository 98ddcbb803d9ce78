// ThreadGovernor: probes the requested thread count and one thread, holds the faster, and
// lengthens its holds while the choice stands.
#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "dem/thread_governor.hpp"

namespace granary::dem {
namespace {

// Feeds the governor steps that take `requested_s` at the requested count and `one_s` at one
// thread; returns the thread count of each step.
std::vector<int> drive(ThreadGovernor& g, long long steps, double requested_s, double one_s) {
    std::vector<int> used;
    for (long long k = 0; k < steps; ++k) {
        used.push_back(g.threads());
        g.step_took(g.threads() == 1 ? one_s : requested_s);
    }
    return used;
}

long long count(const std::vector<int>& v, int threads) { return std::count(v.begin(), v.end(), threads); }

TEST(ThreadGovernor, OneRequestedThreadIsAlwaysOne) {
    ThreadGovernor g(1);
    EXPECT_EQ(count(drive(g, 5000, 1.0, 1.0), 1), 5000);
}

TEST(ThreadGovernor, KeepsTheRequestedCountWhenItIsFaster) {
    ThreadGovernor g(2);
    const std::vector<int> used = drive(g, 10000, 1e-3, 1.7e-3);
    // Only the one-thread probes (kProbeSteps per cycle) run on one thread.
    EXPECT_LT(count(used, 1), 10000 / 20);
    EXPECT_EQ(used.back(), 2);
}

TEST(ThreadGovernor, DropsToOneThreadWhenThatIsFasterAndComesBack) {
    ThreadGovernor g(2);
    // A loaded machine: two threads are twenty times slower.
    std::vector<int> used = drive(g, 20000, 20e-3, 1e-3);
    EXPECT_GT(count(used, 1), 19000);
    EXPECT_EQ(used.back(), 1);
    // The load goes away: the probe after the current hold (at most kMaxHoldSteps) finds two
    // threads faster again.
    used = drive(g, 40000, 0.6e-3, 1e-3);
    EXPECT_EQ(used.back(), 2);
    EXPECT_GT(count(used, 2), 40000 - ThreadGovernor::kMaxHoldSteps - 1000);
}

TEST(ThreadGovernor, HoldsGrowWhileTheChoiceStands) {
    ThreadGovernor g(2);
    const std::vector<int> used = drive(g, 200000, 20e-3, 1e-3);
    // Probes of the requested count get rarer: the 2-thread steps are a few probes of 50.
    EXPECT_LT(count(used, 2), 12 * ThreadGovernor::kProbeSteps);
}

}  // namespace
}  // namespace granary::dem
