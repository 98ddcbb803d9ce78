// Rolling resistance: a sphere rolling without slip on a plane decelerates at mu_r g / 1.4
// (torque mu_r |F_n| R against the rotation; I = 0.4 m R^2). contact-model.md, "Check".
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "contact_test_support.hpp"
#include "dem/system.hpp"

namespace granary::dem {
namespace {

struct RollingCase {
    RollingModel model;
    const char* name;
};

class RollingResistance : public ::testing::TestWithParam<RollingCase> {};

TEST_P(RollingResistance, SphereRollingOnPlaneDeceleratesAtMuRGOverOnePointFour) {
    const double radius = 5e-3, youngs = 5e7, poisson = 0.25, density = 2500, g = 9.81;
    const double mu_r = 0.1, v0 = 0.5;
    const double mass = test::sphere_mass(radius, density);
    const double youngs_eff = 1.0 / ((1 - poisson * poisson) / youngs + (1 - poisson * poisson) / 1e20);
    // Start at the static overlap, rolling without slip (omega_y = v/R for motion along +x).
    const double delta_eq = std::pow(mass * g / (4.0 / 3.0 * youngs_eff * std::sqrt(radius)), 2.0 / 3.0);

    SystemSettings s;
    s.time_step_s = 1e-5;  // 5 % of the Rayleigh time (1.9e-4 s)
    s.gravity_m_s2 = Vec3(0, 0, -g);
    s.rolling = GetParam().model;
    s.rolling_parameters.epsd_viscous_damping = 0.3;
    s.skin_m = 0.2 * radius;
    s.threads = 1;
    s.force_lanes = 1;
    System sys(s);
    const int ball = sys.materials.add_type("ball", {youngs, poisson, density});
    const int floor = sys.materials.add_type("floor", {1e20, poisson, density});
    sys.materials.set_pair(ball, ball, {0.5, 0.5, mu_r});
    sys.materials.set_pair(ball, floor, {0.5, 0.5, mu_r});
    sys.add_wall(std::make_unique<PlaneWall>(floor, "floor", Vec3::Zero(), Vec3::UnitZ(), false));
    sys.add_particle(Vec3(0, 0, radius - delta_eq), Vec3(v0, 0, 0), radius, ball);
    sys.particles.angular_velocity[0] = Vec3(0, v0 / radius, 0);

    // Least-squares slope of v_x(t) over [0.05 s, 0.3 s] (after the spring has wound up to
    // its cap; the sphere stops at about 0.71 s).
    const double expected = mu_r * g / 1.4;
    double st = 0, sv = 0, stt = 0, stv = 0, n = 0, max_slip = 0;
    while (sys.time() < 0.3) {
        sys.step();
        const double t = sys.time(), v = sys.particles.velocity[0].x();
        if (t < 0.05) continue;
        st += t; sv += v; stt += t * t; stv += t * v; n += 1;
        max_slip = std::max(max_slip, std::abs(v - radius * sys.particles.angular_velocity[0].y()));
    }
    const double deceleration = -(n * stv - st * sv) / (n * stt - st * st);
    std::printf("[rolling] %-5s deceleration %.5f m/s2, mu_r g/1.4 = %.5f (%.3f %%), max |slip| %.1e m/s\n",
                GetParam().name, deceleration, expected, 100 * test::relative_error(deceleration, expected),
                max_slip);
    EXPECT_LT(test::relative_error(deceleration, expected), 0.01);
    EXPECT_LT(max_slip, 1e-3 * v0);  // rolling, not sliding
    EXPECT_NEAR(sys.particles.position[0].z(), radius - delta_eq, 0.05 * delta_eq);  // stays seated
}

INSTANTIATE_TEST_SUITE_P(Models, RollingResistance,
                         ::testing::Values(RollingCase{RollingModel::epsd2, "epsd2"},
                                           RollingCase{RollingModel::cdt, "cdt"},
                                           RollingCase{RollingModel::epsd, "epsd"}),
                         [](const auto& info) { return std::string(info.param.name); });

// Without rolling resistance a rolling sphere keeps its speed.
TEST(RollingResistance, SphereRollingWithoutResistanceKeepsItsSpeed) {
    const double radius = 5e-3, v0 = 0.5;
    SystemSettings s;
    s.time_step_s = 1e-5;
    s.rolling = RollingModel::none;
    s.skin_m = 0.2 * radius;
    System sys(s);
    const int ball = sys.materials.add_type("ball", {5e7, 0.25, 2500});
    const int floor = sys.materials.add_type("floor", {1e20, 0.25, 2500});
    sys.materials.set_pair(ball, ball, {0.5, 0.5, 0.1});
    sys.materials.set_pair(ball, floor, {0.5, 0.5, 0.1});
    sys.add_wall(std::make_unique<PlaneWall>(floor, "floor", Vec3::Zero(), Vec3::UnitZ(), false));
    sys.add_particle(Vec3(0, 0, radius - 1.9e-6), Vec3(v0, 0, 0), radius, ball);
    sys.particles.angular_velocity[0] = Vec3(0, v0 / radius, 0);
    sys.run(20000);
    EXPECT_NEAR(sys.particles.velocity[0].x(), v0, 1e-3 * v0);
}

}  // namespace
}  // namespace granary::dem
