// More threads than force lanes: the lanes are cut into sub-segments, one per thread, and the
// results stay bit-identical to those of one thread (the lanes' own sum order), through
// rebuilds, removals and restarts of the team.
#include <gtest/gtest.h>

#include <cstring>
#include <memory>
#include <vector>

#include "contact_test_support.hpp"
#include "dem/system.hpp"

namespace granary::dem {
namespace {

// Removes the grains that have come to the floor's first layer, at rebuilds.
class RemoveNearFloor : public StepHook {
public:
    explicit RemoveNearFloor(double z_m) : z_(z_m) {}
    void select_removals(const System& s, std::vector<char>& flags) override {
        for (std::size_t i = 0; i < s.particles.size(); ++i)
            if (s.particles.position[i].z() < z_ && s.particles.id[i] % 7 == 0) flags[i] = 1;
    }

private:
    double z_;
};

struct Outcome {
    int segments = 0;
    std::vector<std::int64_t> id;
    std::vector<Vec3> position, velocity, angular_velocity, force, torque;
    long long rebuilds = 0;
    int contacts = 0;
};

Outcome pour(int threads) {
    const test::BoxSpec box{.count = 2000, .side = 0.05};
    SystemSettings s = test::box_settings();
    s.threads = threads;
    s.adapt_threads = false;  // the count asked for, throughout
    System sys(s);
    test::add_box_materials_and_walls(sys, box);
    test::add_box_particles(sys, box);
    Rng rng(3);  // stirred: many contacts and rebuilds within a few hundred steps
    for (Vec3& v : sys.particles.velocity) v = Vec3(rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5));
    RemoveNearFloor hook(0.0035);
    sys.add_hook(&hook);
    sys.run(250);
    for (int k = 0; k < 5; ++k) sys.step();  // steps out of the team too
    sys.run(150);
    const ParticleStore& p = sys.particles;
    return {sys.pair_force_segments(), p.id, p.position, p.velocity, p.angular_velocity, p.force, p.torque, sys.rebuild_count(), sys.contact_count()};
}

template <class T>
bool same_bytes(const std::vector<T>& a, const std::vector<T>& b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), sizeof(T) * a.size()) == 0;
}

TEST(ManyThreads, ResultsAreBitIdenticalForOneToSixteenThreads) {
    const Outcome one = pour(1);
    std::printf("[many threads] %zu particles left, %lld rebuilds, %d contacts\n", one.id.size(), one.rebuilds,
                one.contacts);
    ASSERT_GT(one.rebuilds, 3);
    ASSERT_LT(one.id.size(), 2000u) << "some grains were removed";
    ASSERT_GT(one.contacts, 100);
    for (int threads : {2, 3, 8, 16}) {
        const Outcome other = pour(threads);
        EXPECT_EQ(other.segments, threads > 2 ? threads : 0) << threads << " threads: one sub-segment each";
        EXPECT_EQ(other.rebuilds, one.rebuilds) << threads << " threads";
        EXPECT_TRUE(same_bytes(other.id, one.id)) << threads << " threads";
        EXPECT_TRUE(same_bytes(other.position, one.position)) << threads << " threads";
        EXPECT_TRUE(same_bytes(other.velocity, one.velocity)) << threads << " threads";
        EXPECT_TRUE(same_bytes(other.angular_velocity, one.angular_velocity)) << threads << " threads";
        EXPECT_TRUE(same_bytes(other.force, one.force)) << threads << " threads";
        EXPECT_TRUE(same_bytes(other.torque, one.torque)) << threads << " threads";
    }
}

}  // namespace
}  // namespace granary::dem
