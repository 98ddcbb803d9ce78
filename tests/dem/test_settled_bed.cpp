// A bed of 1000 polydisperse spheres poured into a five-plane box comes to rest.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "contact_test_support.hpp"
#include "dem/system.hpp"

namespace granary::dem {
namespace {

TEST(SettledBed, ThousandSpheresInFivePlaneBoxComeToRest) {
    const test::BoxSpec box;
    SystemSettings s = test::box_settings();
    s.threads = 1;
    System sys(s);
    test::add_box_materials_and_walls(sys, box);
    test::add_box_particles(sys, box);
    ASSERT_EQ(sys.particles.size(), 1000u);

    const double g = 9.81;
    const ParticleStore& p = sys.particles;
    auto potential = [&] {
        double e = 0.0;
        for (std::size_t i = 0; i < p.size(); ++i) e += p.mass[i] * g * p.position[i].z();
        return e;
    };
    // Kinetic energy of translation and of rotation about horizontal axes. Spin about the
    // vertical is left out: a grain touching only the floor spins about the contact normal
    // without resistance (the model, like LIGGGHTS's, has no twisting torque), so it keeps the
    // twist the pour gave it; it is reported and bounded separately.
    auto moving_energy = [&] {
        double e = 0.0;
        for (std::size_t i = 0; i < p.size(); ++i) {
            const Vec3& w = p.angular_velocity[i];
            e += 0.5 * p.mass[i] * p.velocity[i].squaredNorm() +
                 0.5 / p.inv_inertia[i] * (w.x() * w.x() + w.y() * w.y());
        }
        return e;
    };
    const double initial_potential = potential();

    // "At rest": that energy below 1e-8 of M g z (r.m.s. speed ~ 1e-5 m/s), checked every
    // 0.025 s. The pour takes about 0.55 s.
    double rest_time = -1.0;
    while (sys.time() < 1.5) {
        sys.run(1250);
        if (moving_energy() < 1e-8 * potential()) {
            rest_time = sys.time();
            break;
        }
    }
    double z_max = 0.0, z_min = 1.0;
    bool inside = true;
    for (std::size_t i = 0; i < p.size(); ++i) {
        const Vec3& x = p.position[i];
        z_max = std::max(z_max, x.z() + p.radius[i]);
        z_min = std::min(z_min, x.z() - p.radius[i]);
        inside = inside && x.x() > 0 && x.x() < box.side && x.y() > 0 && x.y() < box.side;
    }
    const double ke = sys.kinetic_energy(), moving = moving_energy(), pe = potential();
    std::printf("[settled bed] at rest after %.3f s (%lld steps, %lld rebuilds): KE without twist %.2e J"
                " = %.1e of M g z; with the free twist of floor grains %.2e J = %.1e; %d contacts,"
                " bed top %.1f mm\n",
                rest_time, sys.step_count(), sys.rebuild_count(), moving, moving / pe, ke, ke / pe,
                sys.contact_count(), 1e3 * z_max);
    ASSERT_GT(rest_time, 0.0) << "KE without twist " << moving << " J after " << sys.time() << " s";
    EXPECT_EQ(p.size(), 1000u);
    EXPECT_TRUE(inside);
    EXPECT_GT(z_min, -1e-4);                     // nobody through the floor
    EXPECT_GT(sys.contact_count(), 1500);        // a packed bed, about two contacts per grain
    EXPECT_LT(pe, 0.8 * initial_potential);      // it fell and packed
    EXPECT_LT(std::sqrt(2 * moving / p.total_mass()), 1e-4);  // r.m.s. speed
    EXPECT_LT(ke, 1e-4 * pe);                    // twist included
}

}  // namespace
}  // namespace granary::dem
