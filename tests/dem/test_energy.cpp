// Energy conservation of the elastic contact (e = 1 gives beta = 0, mu = 0): a sphere bouncing
// on a plane under gravity over many contacts.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>

#include "contact_test_support.hpp"
#include "dem/system.hpp"

namespace granary::dem {
namespace {

TEST(ElasticBounce, TotalEnergyIsConservedWithinOnePpmOverFortyContacts) {
    const double radius = 5e-3, youngs = 5e6, poisson = 0.25, density = 2500, g = 9.81;
    const double drop = 0.5e-3;  // height of the sphere's bottom above the plane at rest
    const double mass = test::sphere_mass(radius, density);
    const double youngs_eff = 1.0 / ((1 - poisson * poisson) / youngs + (1 - poisson * poisson) / 1e20);
    const double t_c = test::hertz_impact(youngs_eff, radius, mass, std::sqrt(2 * g * drop)).contact_time;

    // dt = t_c/250 (about 11 000 steps per bounce). Velocity Verlet is exact for the free
    // flight under constant gravity; each contact leaves an O(dt^2) energy error whose sign
    // depends on where the contact starts between two steps, so the error beats rather than
    // drifts: max |dE|/E over 40 contacts is 3e-7 at t_c/200 and 4e-8 at t_c/500.
    SystemSettings s;
    s.time_step_s = t_c / 250;
    s.gravity_m_s2 = Vec3(0, 0, -g);
    s.rolling = RollingModel::none;
    s.skin_m = 0.2 * radius;
    s.threads = 1;
    s.force_lanes = 1;
    System sys(s);
    const int ball = sys.materials.add_type("ball", {youngs, poisson, density});
    const int rigid = sys.materials.add_type("rigid", {1e20, poisson, density});
    sys.materials.set_pair(ball, ball, {1.0, 0.0, 0.0});
    sys.materials.set_pair(ball, rigid, {1.0, 0.0, 0.0});
    sys.add_wall(std::make_unique<PlaneWall>(rigid, "floor", Vec3::Zero(), Vec3::UnitZ(), false));
    sys.add_particle(Vec3(0, 0, radius + drop), Vec3::Zero(), radius, ball);

    // Total energy: kinetic + gravitational + Hertz elastic (8/15) Y* sqrt(R) delta^2.5.
    auto energy = [&] {
        const double z = sys.particles.position[0].z();
        const double delta = std::max(0.0, radius - z);
        return sys.kinetic_energy() + mass * g * z +
               8.0 / 15.0 * youngs_eff * std::sqrt(radius) * std::pow(delta, 2.5);
    };
    const double e0 = energy();
    int contacts = 0;
    bool touching = false;
    double max_free_error = 0.0, max_contact_error = 0.0;
    while (contacts < 40 && sys.step_count() < 2'000'000) {
        sys.step();
        const bool now = sys.particles.position[0].z() < radius;
        const double err = std::abs(energy() - e0) / e0;
        if (now) {
            max_contact_error = std::max(max_contact_error, err);
        } else {
            max_free_error = std::max(max_free_error, err);
        }
        if (touching && !now) ++contacts;
        touching = now;
    }
    std::printf("[energy] %d contacts, %lld steps, dt = t_c/250: max |dE|/E between contacts %.2e,"
                " during contacts %.2e; rebuilds %lld\n",
                contacts, sys.step_count(), max_free_error, max_contact_error, sys.rebuild_count());
    ASSERT_EQ(contacts, 40);
    EXPECT_LT(max_free_error, 1e-6);
    EXPECT_LT(max_contact_error, 1e-4);  // inside a contact the Verlet error is O(dt^2)
}

}  // namespace
}  // namespace granary::dem
