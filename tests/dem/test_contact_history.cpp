// Contact history lifetime in the System: the shear displacement advances exactly once per
// step (also on the first step and when forces are recomputed after a set-up change between
// steps), and a pair's history is reset when the pair separates (the engine's choice; LIGGGHTS
// keeps it until the next rebuild).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <numbers>

#include "dem/system.hpp"

namespace granary::dem {
namespace {

constexpr double radius = 2e-3;

// Two touching spheres on the x axis closing at 0.2 m/s with a tangential relative velocity
// of 0.1 m/s along y; elastic (no dashpot) and sticking. A far, inactive plane serves to
// change the set-up between steps.
std::unique_ptr<System> sliding_pair() {
    SystemSettings s;
    s.time_step_s = 1e-6;
    s.gravity_m_s2 = Vec3::Zero();
    s.rolling = RollingModel::epsd2;
    s.skin_m = 2e-4;
    auto sys = std::make_unique<System>(s);
    const int grain = sys->materials.add_type("grain", {1e8, 0.25, 2500});
    sys->materials.set_pair(grain, grain, {1.0, 0.8, 0.1});
    sys->add_wall(std::make_unique<PlaneWall>(grain, "far", Vec3(0, 0, -1), Vec3::UnitZ(), false));
    sys->set_wall_active(0, false);
    const double gap = 2 * radius - 1e-6;  // already overlapping by 1 um
    sys->add_particle(Vec3(0, 0, 0), Vec3(0.1, 0.05, 0), radius, 0);
    sys->add_particle(Vec3(gap, 0, 0), Vec3(-0.1, -0.05, 0), radius, 0);
    return sys;
}

const ContactHistory& only_history(const System& sys) {
    EXPECT_EQ(sys.neighbors().pair_count(), 1u);
    return sys.neighbors().history.at(0);
}

TEST(ContactHistory, FirstStepAdvancesTheShearDisplacementOnce) {
    auto sys = sliding_pair();
    sys->step();
    ASSERT_EQ(sys->contact_count(), 1);
    // Owner: particle 0 (equal radii, lower id); v_t = (v_0 - v_1)_t = (0, 0.1, 0).
    const Vec3 xi = only_history(*sys).shear_displacement;
    const double one_increment = 0.1 * sys->settings().time_step_s;
    EXPECT_NEAR(xi.y(), one_increment, 1e-3 * one_increment);
    EXPECT_NEAR(xi.x(), 0.0, 1e-3 * one_increment);
    EXPECT_NEAR(xi.z(), 0.0, 1e-3 * one_increment);
}

TEST(ContactHistory, RecomputingStaleForcesBetweenStepsDoesNotAdvanceHistories) {
    auto plain = sliding_pair();
    auto touched = sliding_pair();
    for (int k = 0; k < 50; ++k) {
        plain->step();
        touched->set_wall_active(0, false);  // marks forces stale and a rebuild pending
        touched->step();
    }
    ASSERT_EQ(plain->contact_count(), 1);
    EXPECT_EQ(touched->rebuild_count(), plain->rebuild_count() + 49);  // both build at step 1
    const ContactHistory& a = only_history(*plain);
    const ContactHistory& b = only_history(*touched);
    EXPECT_GT(a.shear_displacement.norm(), 30 * 0.1 * plain->settings().time_step_s);
    EXPECT_LT((a.shear_displacement - b.shear_displacement).norm(), 1e-9 * a.shear_displacement.norm());
    EXPECT_LE((a.rolling_torque - b.rolling_torque).norm(), 1e-9 * a.rolling_torque.norm());
    EXPECT_LT((plain->particles.velocity[0] - touched->particles.velocity[0]).norm(), 1e-12);
}

TEST(ContactHistory, PairHistoryIsResetWhenThePairSeparates) {
    auto sys = sliding_pair();
    sys->step();
    ASSERT_FALSE(only_history(*sys).empty());
    // Reverse the normal approach: the spheres now fly apart.
    sys->particles.velocity[0].x() = -0.1;
    sys->particles.velocity[1].x() = 0.1;
    while (sys->contact_count() == 1 && sys->step_count() < 1000) sys->step();
    sys->step();
    ASSERT_EQ(sys->contact_count(), 0);
    ASSERT_EQ(sys->neighbors().pair_count(), 1u);  // still within the skin: still listed
    EXPECT_TRUE(only_history(*sys).empty());
}

// A sphere held on a 10 deg incline by its loaded tangential spring and rolling spring (wall
// contact histories) stays put across neighbour rebuilds: losing either history would let it
// creep down the slope by about |xi| ~ 0.5 um at each rebuild.
TEST(ContactHistory, SphereHeldOnAnInclineByItsWallHistoriesStaysPutAcrossRebuilds) {
    const double R = 5e-3, slope = 10.0 * std::numbers::pi / 180;
    auto make = [&] {
        SystemSettings s;
        s.time_step_s = 1e-5;
        s.skin_m = 5e-4;
        s.threads = 1;
        s.rolling = RollingModel::epsd2;
        s.gravity_m_s2 = 9.81 * Vec3(std::sin(slope), 0, -std::cos(slope));  // plane z = 0 tilted
        auto sys = std::make_unique<System>(s);
        const int ball = sys->materials.add_type("ball", {5e7, 0.25, 2500});
        const int steel = sys->materials.add_type("steel", {1e20, 0.3, 7800});
        sys->materials.set_pair(ball, ball, {0.3, 0.5, 0.3});
        sys->materials.set_pair(ball, steel, {0.3, 0.5, 0.3});
        sys->add_wall(std::make_unique<PlaneWall>(steel, "slope", Vec3::Zero(), Vec3::UnitZ(), false));
        sys->add_wall(std::make_unique<PlaneWall>(steel, "far", Vec3(0, 0, 10), Vec3::UnitZ(), false));
        sys->set_wall_active(1, false);
        sys->add_particle(Vec3(0, 0, R - 1e-6), Vec3::Zero(), R, ball);
        return sys;
    };
    auto plain = make();
    auto rebuilt = make();
    plain->run(20000);  // 0.2 s: settled, springs loaded
    rebuilt->run(20000);
    const Vec3 settled = plain->particles.position[0];
    for (int k = 0; k < 200; ++k) {
        rebuilt->set_wall_active(1, false);  // forces a rebuild (and a force recompute)
        rebuilt->run(50);
        plain->run(50);
    }
    EXPECT_GE(rebuilt->rebuild_count(), plain->rebuild_count() + 200);
    const double creep = (plain->particles.position[0] - settled).norm();
    const double apart = (rebuilt->particles.position[0] - plain->particles.position[0]).norm();
    std::printf("[history] sphere on a 10 deg incline: creep over 0.1 s %.2e m; with 200 forced rebuilds"
                " %.2e m further\n", creep, apart);
    EXPECT_LT(creep, 1e-8);
    EXPECT_LT(apart, 1e-9);
}

}  // namespace
}  // namespace granary::dem
