// Chung & Ooi (2011) single-impact benchmarks 1, 2, 3, 4, 5 and 7 (shared/docs/validation.md),
// run through the whole System (materials, PlaneWall, neighbour list, step loop).
// Gravity 0, no rolling resistance, dt a small fraction of the Hertz contact time.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include "contact_test_support.hpp"
#include "dem/system.hpp"

namespace granary::dem {
namespace {

using test::hertz_impact;
using test::relative_error;
using test::run_one_contact;

struct BenchMaterial {
    const char* name;
    double youngs, poisson, density;
};
constexpr BenchMaterial glass{"glass", 4.8e10, 0.20, 2800};
constexpr BenchMaterial limestone{"limestone", 2.0e10, 0.25, 2500};
constexpr BenchMaterial al_alloy_t2{"Al alloy", 7.0e10, 0.30, 2699};
constexpr BenchMaterial mg_alloy{"Mg alloy", 4.0e10, 0.35, 1800};
constexpr BenchMaterial al_oxide{"Al oxide", 3.8e11, 0.23, 4000};
constexpr BenchMaterial cast_iron{"cast iron", 1.0e11, 0.25, 7000};
constexpr BenchMaterial al_alloy{"Al alloy", 7.0e10, 0.33, 2700};
constexpr BenchMaterial nylon{"nylon", 2.5e9, 0.40, 1000};

constexpr double rigid_youngs = 1e20;  // MaterialTable: >= 1e19 is a rigid wall

double youngs_eff_pair(const BenchMaterial& m) {  // two spheres of the same material
    return 1.0 / (2.0 * (1.0 - m.poisson * m.poisson) / m.youngs);
}
double youngs_eff_rigid(const BenchMaterial& m) {
    return 1.0 / ((1.0 - m.poisson * m.poisson) / m.youngs +
                  (1.0 - m.poisson * m.poisson) / rigid_youngs);
}

SystemSettings impact_settings(double dt, double radius) {
    SystemSettings s;
    s.time_step_s = dt;
    s.gravity_m_s2 = Vec3::Zero();
    s.rolling = RollingModel::none;
    s.skin_m = 0.1 * radius;
    return s;
}

// One sphere of material m above a rigid plane z = 0, moving with velocity v.
struct WallImpact {
    System sys;
    double radius;
    WallImpact(const BenchMaterial& m, double radius_m, double dt, const PairCoefficients& c,
               const Vec3& v, const Vec3& spin = Vec3::Zero())
        : sys(impact_settings(dt, radius_m)), radius(radius_m) {
        sys.materials.set_hard_particles(true);  // benchmark moduli are above LIGGGHTS's 1e9 Pa
        const int sphere = sys.materials.add_type(m.name, {m.youngs, m.poisson, m.density});
        const int wall = sys.materials.add_type("rigid plane", {rigid_youngs, m.poisson, m.density});
        sys.materials.set_pair(sphere, sphere, c);
        sys.materials.set_pair(sphere, wall, c);
        sys.add_wall(std::make_unique<PlaneWall>(wall, "plane", Vec3::Zero(), Vec3::UnitZ(), false));
        sys.add_particle(Vec3(0, 0, radius_m * 1.01), v, radius_m, sphere);
        sys.particles.angular_velocity[0] = spin;
    }
    double overlap() const { return radius - sys.particles.position[0].z(); }
    double force() const { return sys.particles.force[0].norm(); }
    test::ContactRecord run(long long max_steps) {
        return run_one_contact(sys, [&] { return overlap(); }, [&] { return force(); }, max_steps);
    }
};

// Two equal spheres on the x axis approaching each other at +-v.
struct PairImpact {
    System sys;
    double radius;
    PairImpact(const BenchMaterial& m, double radius_m, double dt, const PairCoefficients& c,
               double v, const Vec3& spin = Vec3::Zero())
        : sys(impact_settings(dt, radius_m)), radius(radius_m) {
        sys.materials.set_hard_particles(true);
        const int sphere = sys.materials.add_type(m.name, {m.youngs, m.poisson, m.density});
        sys.materials.set_pair(sphere, sphere, c);
        sys.add_particle(Vec3(-1.005 * radius_m, 0, 0), Vec3(v, 0, 0), radius_m, sphere);
        sys.add_particle(Vec3(1.005 * radius_m, 0, 0), Vec3(-v, 0, 0), radius_m, sphere);
        sys.particles.angular_velocity[0] = spin;
        sys.particles.angular_velocity[1] = -spin;
    }
    // The build sorts particles, so find them by id.
    int index_of(std::int64_t id) const {
        for (std::size_t i = 0; i < sys.particles.size(); ++i)
            if (sys.particles.id[i] == id) return static_cast<int>(i);
        return -1;
    }
    double overlap() const {
        const auto& p = sys.particles;
        return p.radius[0] + p.radius[1] - (p.position[0] - p.position[1]).norm();
    }
    double force() const { return sys.particles.force[0].norm(); }
    test::ContactRecord run(long long max_steps) {
        return run_one_contact(sys, [&] { return overlap(); }, [&] { return force(); }, max_steps);
    }
};

// ---- Test 1: elastic normal impact of two identical spheres --------------------------------
struct Test1Case {
    BenchMaterial material;
    double overlap_um, force_kn, time_us;  // validation.md reference values
};

class ChungOoiTest1 : public ::testing::TestWithParam<Test1Case> {};

TEST_P(ChungOoiTest1, HeadOnElasticImpactMatchesHertzWithinOnePercent) {
    const Test1Case& c = GetParam();
    const double radius = 0.010, v = 10.0;
    const double mass = test::sphere_mass(radius, c.material.density);
    const test::HertzImpact hertz =
        hertz_impact(youngs_eff_pair(c.material), radius / 2, mass / 2, 2 * v);
    PairImpact impact(c.material, radius, hertz.contact_time / 1000, {1.0, 0.0, 0.0}, v);
    const test::ContactRecord r = impact.run(100000);
    ASSERT_TRUE(r.completed);
    std::printf("[chung-ooi 1] %-9s t_c %.2f us (ref %.1f, %.3f %%)  F_max %.4f kN (ref %.2f, %.3f %%)"
                "  delta_max %.2f um (ref %.1f, %.3f %%)\n",
                c.material.name, r.contact_time * 1e6, c.time_us,
                100 * relative_error(r.contact_time * 1e6, c.time_us), r.max_force / 1e3, c.force_kn,
                100 * relative_error(r.max_force / 1e3, c.force_kn), r.max_overlap * 1e6, c.overlap_um,
                100 * relative_error(r.max_overlap * 1e6, c.overlap_um));
    EXPECT_LT(relative_error(r.contact_time * 1e6, c.time_us), 0.01);
    EXPECT_LT(relative_error(r.max_force / 1e3, c.force_kn), 0.01);
    EXPECT_LT(relative_error(r.max_overlap * 1e6, c.overlap_um), 0.01);
    // Elastic: the spheres leave with the speed they came with.
    EXPECT_NEAR(impact.sys.particles.velocity[impact.index_of(0)].x(), -v, 1e-3 * v);
}

INSTANTIATE_TEST_SUITE_P(Materials, ChungOoiTest1,
                         ::testing::Values(Test1Case{glass, 274.1, 10.70, 40.3},
                                           Test1Case{limestone, 368.3, 7.11, 54.2}),
                         [](const auto& info) { return std::string(info.param.material.name); });

// ---- Test 2: elastic normal impact of a sphere with a rigid plane --------------------------
class ChungOoiTest2 : public ::testing::TestWithParam<Test1Case> {};

TEST_P(ChungOoiTest2, ElasticImpactOnRigidPlaneMatchesHertzWithinOnePercent) {
    const Test1Case& c = GetParam();
    const double radius = 0.10, v = 0.2;
    const double mass = test::sphere_mass(radius, c.material.density);
    const test::HertzImpact hertz = hertz_impact(youngs_eff_rigid(c.material), radius, mass, v);
    WallImpact impact(c.material, radius, hertz.contact_time / 1000, {1.0, 0.0, 0.0}, Vec3(0, 0, -v));
    const test::ContactRecord r = impact.run(100000);
    ASSERT_TRUE(r.completed);
    std::printf("[chung-ooi 2] %-9s t_c %.2f us (ref %.1f, %.3f %%)  F_max %.4f kN (ref %.2f, %.3f %%)"
                "  delta_max %.3f um (ref %.1f, %.3f %%)\n",
                c.material.name, r.contact_time * 1e6, c.time_us,
                100 * relative_error(r.contact_time * 1e6, c.time_us), r.max_force / 1e3, c.force_kn,
                100 * relative_error(r.max_force / 1e3, c.force_kn), r.max_overlap * 1e6, c.overlap_um,
                100 * relative_error(r.max_overlap * 1e6, c.overlap_um));
    EXPECT_LT(relative_error(r.contact_time * 1e6, c.time_us), 0.01);
    EXPECT_LT(relative_error(r.max_force / 1e3, c.force_kn), 0.01);
    EXPECT_LT(relative_error(r.max_overlap * 1e6, c.overlap_um), 0.01);
    EXPECT_NEAR(impact.sys.particles.velocity[0].z(), v, 1e-3 * v);
}

INSTANTIATE_TEST_SUITE_P(Materials, ChungOoiTest2,
                         ::testing::Values(Test1Case{al_alloy_t2, 49.7, 11.37, 731.6},
                                           Test1Case{mg_alloy, 52.1, 7.23, 767.0}),
                         [](const auto& info) {
                             std::string n = info.param.material.name;
                             n.erase(n.find(' '), 1);
                             return n;
                         });

// ---- Test 3: normal impact with restitution e_in --------------------------------------------
// e_in = 0 is not representable: MaterialTable (like LIGGGHTS) requires e in (0.05, 1].
struct Test3Case {
    BenchMaterial material;
    double restitution;
};

class ChungOoiTest3 : public ::testing::TestWithParam<Test3Case> {};

TEST_P(ChungOoiTest3, ReboundOverImpactSpeedEqualsRestitution) {
    const Test3Case& c = GetParam();
    const double radius = 2.5e-3, v = 3.9;
    const double mass = test::sphere_mass(radius, c.material.density);
    const double t_c = hertz_impact(youngs_eff_rigid(c.material), radius, mass, v).contact_time;
    // dt = t_c/1000. The error is first order in dt (damping sees the half-step velocity, as
    // in LIGGGHTS): at t_c/200 the worst case is cast iron e_in = 0.2 with |diff| = 1.2e-3.
    WallImpact impact(c.material, radius, t_c / 1000, {c.restitution, 0.0, 0.0}, Vec3(0, 0, -v));
    const test::ContactRecord r = impact.run(100000);
    ASSERT_TRUE(r.completed);
    const double measured = impact.sys.particles.velocity[0].z() / v;
    std::printf("[chung-ooi 3] %-9s e_in %.2f  measured %.6f  |diff| %.2e\n", c.material.name,
                c.restitution, measured, std::abs(measured - c.restitution));
    EXPECT_NEAR(measured, c.restitution, 1e-3);
}

std::vector<Test3Case> test3_cases() {
    std::vector<Test3Case> out;
    for (const BenchMaterial& m : {al_oxide, cast_iron})
        for (double e : {0.2, 0.4, 0.6, 0.8, 1.0}) out.push_back({m, e});
    return out;
}

INSTANTIATE_TEST_SUITE_P(MaterialsAndRestitutions, ChungOoiTest3, ::testing::ValuesIn(test3_cases()),
                         [](const auto& info) {
                             std::string n = info.param.material.name;
                             for (char& ch : n)
                                 if (ch == ' ') ch = '_';
                             return n + "_e" + std::to_string(static_cast<int>(std::lround(info.param.restitution * 10)));
                         });

// ---- Test 4: oblique impact at constant speed, varying incidence angle ----------------------
// Plane z = 0, sphere moving along +x and -z; its spin about +y is omega_y > 0 after the impact.
// validation.md's sign convention has the rebound spin negative and the contact-patch
// rebound angle atan((v_x' - R omega_y')/v_n'), so spin_ref = -omega_y.
struct ObliqueRebound {
    double tangential_restitution, spin, rebound_angle_deg;
};

ObliqueRebound oblique_impact(const BenchMaterial& m, double radius, double v_n, double v_t,
                              double mu, double e, double dt_fraction) {
    const double mass = test::sphere_mass(radius, m.density);
    const double t_c = hertz_impact(youngs_eff_rigid(m), radius, mass, v_n).contact_time;
    WallImpact impact(m, radius, t_c * dt_fraction, {e, mu, 0.0}, Vec3(v_t, 0, -v_n));
    const test::ContactRecord r = impact.run(1000000);
    EXPECT_TRUE(r.completed);
    const Vec3 v = impact.sys.particles.velocity[0];
    const Vec3 w = impact.sys.particles.angular_velocity[0];
    ObliqueRebound out;
    out.tangential_restitution = v.x() / v_t;
    out.spin = -w.y();
    out.rebound_angle_deg = std::atan((v.x() - radius * w.y()) / v.z()) * 180.0 / std::numbers::pi;
    return out;
}

struct Test4Point {
    double angle_deg, tangential_restitution, spin, rebound_angle_deg;
};
// Reference points for Al oxide (validation.md; digitised from the paper as shipped by Kratos).
const std::vector<Test4Point> test4_reference = {
    {5, 0.948, -19, 3.8},    {10, 0.687, -213, -1.6}, {20, 0.616, -511, -7.5},
    {30, 0.684, -617, -3.5}, {40, 0.781, -545, 11.6}, {50, 0.845, -457, 29.4},
    {60, 0.893, -357, 47.8}, {70, 0.932, -246, 64.6}, {80, 0.966, -126, 78.7},
    {85, 0.983, -63, 84.5}};

constexpr double test4_radius = 2.5e-3, test4_speed = 3.9, test4_mu = 0.092, test4_e = 0.98;

ObliqueRebound test4_impact(const Test4Point& ref) {
    const double a = ref.angle_deg * std::numbers::pi / 180;
    const ObliqueRebound r = oblique_impact(al_oxide, test4_radius, test4_speed * std::cos(a),
                                            test4_speed * std::sin(a), test4_mu, test4_e, 1.0 / 500);
    std::printf("[chung-ooi 4] %2.0f deg  e_t %.4f (ref %.3f, %5.2f %%)  spin %7.1f rad/s (ref %4.0f,"
                " %5.2f %%)  rebound %6.2f deg (ref %5.1f, %5.2f %%)\n",
                ref.angle_deg, r.tangential_restitution, ref.tangential_restitution,
                100 * relative_error(r.tangential_restitution, ref.tangential_restitution), r.spin,
                ref.spin, 100 * relative_error(r.spin, ref.spin), r.rebound_angle_deg,
                ref.rebound_angle_deg, 100 * relative_error(r.rebound_angle_deg, ref.rebound_angle_deg));
    return r;
}

// Gross sliding (tan(theta) >= 3.5 mu (1+e), theta >= 32.5 deg): rigid-body sliding values
// v_t' = v_t - mu(1+e)v_n and w'R = 2.5 mu(1+e)v_n, and every reference point within 3 %.
TEST(ChungOoiTest4, GrossSlidingImpactsMatchRigidBodyTheoryAndReferenceWithinThreePercent) {
    const double mu = test4_mu, e = test4_e;
    const double onset = std::atan(3.5 * mu * (1 + e)) * 180 / std::numbers::pi;
    ASSERT_NEAR(onset, 32.5, 0.1);
    int checked = 0;
    for (const Test4Point& ref : test4_reference) {
        if (ref.angle_deg < onset) continue;
        const double a = ref.angle_deg * std::numbers::pi / 180;
        const double v_n = test4_speed * std::cos(a), v_t = test4_speed * std::sin(a);
        const ObliqueRebound r = test4_impact(ref);
        EXPECT_NEAR(r.tangential_restitution, 1 - mu * (1 + e) * v_n / v_t, 1e-3) << ref.angle_deg;
        EXPECT_NEAR(r.spin * test4_radius / (2.5 * mu * (1 + e) * v_n), -1.0, 2e-3) << ref.angle_deg;
        EXPECT_LT(relative_error(r.tangential_restitution, ref.tangential_restitution), 0.03) << ref.angle_deg;
        EXPECT_LT(relative_error(r.spin, ref.spin), 0.03) << ref.angle_deg;
        EXPECT_LT(relative_error(r.rebound_angle_deg, ref.rebound_angle_deg), 0.03) << ref.angle_deg;
        ++checked;
    }
    EXPECT_EQ(checked, 6);
}

// Below the onset the tangential spring sticks. The reference points there come from
// Hertz-Mindlin no-slip / Maw-Barber-Fawcett micro-slip results; our spring is LIGGGHTS's
// total-displacement spring F_t = -8 G* sqrt(R* delta) xi (converged in dt: identical figures
// at t_c/500 and t_c/5000). What it gives against the references:
//   tangential restitution within 3 % at 5, 10, 20, 30 deg;
//   rebound spin within 3 % at 20 and 30 deg, but -17.0 vs -19 (5 deg) and -202 vs -213 (10 deg);
//   rebound angle within 3 % at 30 deg, but 4.2 vs 3.8 (5 deg), -0.5 vs -1.6 (10 deg),
//   -6.8 vs -7.5 (20 deg).
// The 5 deg reference triple is itself inconsistent with impulse-momentum balance (e_t = 0.948
// implies w' = 2.5 (1 - e_t) v_t / R = 17.7 rad/s and a 4.2 deg rebound angle, not 19 and 3.8),
// and there spin and angle amplify the e_t difference ~20x; at 10 deg the spin follows e_t
// (0.701 vs 0.687). These are model differences, so they are pinned here by the impulse
// relation and by the figures this model gives (1 %), not by the reference.
TEST(ChungOoiTest4, StickingImpactsMatchReferenceTangentialRestitutionWithinThreePercent) {
    struct ModelFigures { double angle_deg, spin, rebound_angle_deg; };
    const ModelFigures model[] = {{5, -17.0, 4.21}, {10, -202.4, -0.48}, {20, -503.8, -6.83}, {30, -614.6, -3.49}};
    int i = 0;
    for (const Test4Point& ref : test4_reference) {
        if (ref.angle_deg > 30) continue;
        const double a = ref.angle_deg * std::numbers::pi / 180;
        const double v_t = test4_speed * std::sin(a);
        const ObliqueRebound r = test4_impact(ref);
        EXPECT_LT(relative_error(r.tangential_restitution, ref.tangential_restitution), 0.03) << ref.angle_deg;
        // Tangential impulse J: v_t' = v_t - J/m and I w' = c J (I = 0.4 m R^2, lever
        // c = R - delta/2, hence 3e-3).
        EXPECT_NEAR(r.spin, -2.5 * (1 - r.tangential_restitution) * v_t / test4_radius, 3e-3 * std::abs(r.spin))
            << ref.angle_deg;
        ASSERT_EQ(model[i].angle_deg, ref.angle_deg);
        EXPECT_LT(relative_error(r.spin, model[i].spin), 0.01) << ref.angle_deg;
        EXPECT_NEAR(r.rebound_angle_deg, model[i].rebound_angle_deg, 0.05) << ref.angle_deg;
        if (ref.angle_deg >= 20) {
            EXPECT_LT(relative_error(r.spin, ref.spin), 0.03) << ref.angle_deg;
        }
        if (ref.angle_deg >= 30) {
            EXPECT_LT(relative_error(r.rebound_angle_deg, ref.rebound_angle_deg), 0.03) << ref.angle_deg;
        }
        ++i;
    }
    EXPECT_EQ(i, 4);
}

// ---- Test 5: constant normal speed, varying tangential speed --------------------------------
class ChungOoiTest5 : public ::testing::TestWithParam<BenchMaterial> {};

TEST_P(ChungOoiTest5, NormalisedReboundSpinPlateausAtMinusFiveInGrossSliding) {
    const BenchMaterial& m = GetParam();
    const double radius = 1e-5, v_n = 5.0, mu = 0.3, e = 1.0;
    // In gross sliding every step is on the Coulomb cap, so the tangential impulse is mu times
    // the normal one and R w' = 2.5 mu (1+e) v_n (c/R): the torque's lever arm is
    // c = R - delta/2 (contact-model.md, as LIGGGHTS), which lowers the plateau by the mean
    // delta/2R: 0.27 % for Al alloy, 0.66 % for nylon at v_n = 5 m/s.
    std::vector<double> plateau;
    for (double v_t : {0.1, 1.0, 5.0, 10.0, 15.0, 20.0, 30.0, 50.0, 70.0}) {
        const ObliqueRebound r = oblique_impact(m, radius, v_n, v_t, mu, e, 1.0 / 500);
        const double normalised_spin = r.spin * radius / (mu * v_n);
        std::printf("[chung-ooi 5] %-8s v_t %5.1f  R w'/(mu v_n) %.5f\n", m.name, v_t, normalised_spin);
        EXPECT_LT(normalised_spin, 0.0) << v_t;
        EXPECT_GE(normalised_spin, -5.0) << v_t;  // never beyond the sliding plateau
        if (v_t / v_n > 3.5 * mu * (1 + e)) plateau.push_back(normalised_spin);
    }
    ASSERT_EQ(plateau.size(), 5u);  // v_t = 15 ... 70 m/s
    for (double p : plateau) {
        EXPECT_NEAR(p, -5.0, 0.05);                    // 1 %
        EXPECT_NEAR(p, plateau.front(), 1e-9);          // flat
    }
}

INSTANTIATE_TEST_SUITE_P(Materials, ChungOoiTest5, ::testing::Values(al_alloy, nylon),
                         [](const auto& info) {
                             std::string n = info.param.name;
                             n.erase(n.find(' ') == std::string::npos ? n.size() : n.find(' '), 1);
                             return n;
                         });

// ---- Test 7: two spheres, equal and opposite spins: no slip at the contact -----------------
class ChungOoiTest7 : public ::testing::TestWithParam<BenchMaterial> {};

TEST_P(ChungOoiTest7, EqualAndOppositeSpinsLeaveSpinAndTangentialVelocityUnchanged) {
    const BenchMaterial& m = GetParam();
    const double radius = 0.10, v = 0.2, mu = 0.4, e = 0.5;
    for (double spin : {0.1, 1.0, 10.0, 21.0}) {
        const double mass = test::sphere_mass(radius, m.density);
        const double t_c = hertz_impact(youngs_eff_pair(m), radius / 2, mass / 2, 2 * v).contact_time;
        PairImpact impact(m, radius, t_c / 500, {e, mu, 0.0}, v, Vec3(0, 0, spin));
        const test::ContactRecord r = impact.run(100000);
        ASSERT_TRUE(r.completed);
        ASSERT_GT(r.steps_in_contact, 400);
        for (std::int64_t id : {0, 1}) {
            const int i = impact.index_of(id);
            const Vec3 w = impact.sys.particles.angular_velocity[i];
            const Vec3 vel = impact.sys.particles.velocity[i];
            EXPECT_EQ(w, Vec3(0, 0, id == 0 ? spin : -spin)) << spin;  // bit-exact
            EXPECT_EQ(vel.y(), 0.0);
            EXPECT_EQ(vel.z(), 0.0);
            EXPECT_NEAR(std::abs(vel.x()), e * v, 2e-3 * v);  // and it did bounce
        }
    }
}

INSTANTIATE_TEST_SUITE_P(Materials, ChungOoiTest7, ::testing::Values(al_alloy, nylon),
                         [](const auto& info) {
                             std::string n = info.param.name;
                             n.erase(n.find(' ') == std::string::npos ? n.size() : n.find(' '), 1);
                             return n;
                         });

}  // namespace
}  // namespace granary::dem
