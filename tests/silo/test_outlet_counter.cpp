// The outlet counter: a grain is counted once, when its centre is first seen below the outlet
// plane after having been seen above it, and the events (so the discharged-mass sums) come in
// particle order, whatever the thread count (the check runs inside the parallel drift).
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <vector>

#include "dem/system.hpp"
#include "silo/outlet_counter.hpp"

namespace granary::silo {
namespace {

using dem::System;
using dem::Vec3;

constexpr int kPerSide = 48;         // grains per lattice row: a layer spans several drift chunks
constexpr int kLayers = 2;           // layer 0 starts below the plane z = 0, layer 1 above it
constexpr double kPitch = 0.005;     // [m], wider than any two grains: they never touch

struct FallingLattice {
    std::unique_ptr<System> sys;
    std::unique_ptr<OutletCounter> counter;
};

// Free grains (no walls) on a lattice, two species alternating, falling through z = 0.
FallingLattice falling_lattice(int threads) {
    dem::SystemSettings s;
    s.time_step_s = 2e-5;
    s.skin_m = 5e-4;
    s.threads = threads;
    s.adapt_threads = false;
    FallingLattice f;
    f.sys = std::make_unique<System>(s);
    System& sys = *f.sys;
    const int big = sys.materials.add_type("big", {1e7, 0.25, 1500});
    const int small = sys.materials.add_type("small", {1e7, 0.25, 1500});
    for (int a : {big, small})
        for (int b : {big, small}) sys.materials.set_pair(a, b, {0.5, 0.5, 0.0});
    for (int layer = 0; layer < kLayers; ++layer)
        for (int k = 0; k < kPerSide * kPerSide; ++k) {
            const bool is_big = (k + layer) % 2 == 0;
            const Vec3 x(kPitch * (k % kPerSide), kPitch * (k / kPerSide), kPitch * (layer - 0.5));
            sys.add_particle(x, Vec3::Zero(), is_big ? 0.002 : 0.001, is_big ? big : small);
        }
    f.counter = std::make_unique<OutletCounter>(0.0, -1.0, std::vector<int>{0, 1});
    f.counter->set_counting(true);
    sys.add_hook(f.counter.get());
    // Until the top layer (z = 2.5 mm) is well below the plane: 0.5 g t^2 = 12 mm.
    sys.run(static_cast<long long>(std::ceil(std::sqrt(2 * 0.012 / 9.81) / s.time_step_s)));
    return f;
}

TEST(OutletCounter, CountsEachGrainOnceAndOnlyAfterItWasSeenAbove) {
    const FallingLattice f = falling_lattice(1);
    const std::vector<OutletEvent>& events = f.counter->events();
    // Layer 1 crossed, each grain once; layer 0 started below and is never counted.
    ASSERT_EQ(events.size(), static_cast<std::size_t>((kLayers - 1) * kPerSide * kPerSide));
    const double big_kg = 1500 * 4.0 / 3.0 * M_PI * std::pow(0.002, 3);
    const double small_kg = 1500 * 4.0 / 3.0 * M_PI * std::pow(0.001, 3);
    int big = 0;
    for (const OutletEvent& e : events) {
        EXPECT_NEAR(e.mass_kg, e.species == 0 ? big_kg : small_kg, 1e-15);
        big += e.species == 0;
    }
    EXPECT_EQ(big, static_cast<int>(events.size()) / 2);
    const double total = f.counter->discharged_mass(0) + f.counter->discharged_mass(1);
    EXPECT_NEAR(total, (kLayers - 1) * kPerSide * kPerSide / 2 * (big_kg + small_kg), 1e-12);
}

// A layer crosses in one step: 2 304 events at once, from particles of several drift chunks
// (of 1 024) that two threads see in any order.
TEST(OutletCounter, EventsComeInParticleOrderWhateverTheThreadCount) {
    const FallingLattice one = falling_lattice(1);
    const FallingLattice two = falling_lattice(2);
    const std::vector<OutletEvent>& a = one.counter->events();
    const std::vector<OutletEvent>& b = two.counter->events();
    ASSERT_EQ(a.size(), b.size());
    ASSERT_FALSE(a.empty());
    for (std::size_t k = 0; k < a.size(); ++k) {
        EXPECT_EQ(a[k].time_s, b[k].time_s) << k;
        EXPECT_EQ(a[k].species, b[k].species) << k;
        EXPECT_EQ(a[k].mass_kg, b[k].mass_kg) << k;
    }
    EXPECT_EQ(one.counter->discharged_mass(0), two.counter->discharged_mass(0));
    EXPECT_EQ(one.counter->discharged_mass(1), two.counter->discharged_mass(1));
}

}  // namespace
}  // namespace granary::silo
