// The force kernel HertzHistoryContact<Rolling> against contact-model.md, one rule at a time.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "dem/contact_law.hpp"
#include "dem/material.hpp"

namespace granary::dem {
namespace {

constexpr double dt = 1e-6;

PairConstants constants(double restitution, double mu, double mu_r) {
    MaterialTable t;
    const int a = t.add_type("a", {5e7, 0.3, 2500});
    const int b = t.add_type("b", {2e8, 0.2, 7800});
    t.set_pair(a, b, {restitution, mu, mu_r});
    return t.pair(a, b);
}

// Pair of spheres R_i = 2 mm, R_j = 3 mm overlapping by delta along e_n = +z (j below i).
ContactState pair_state(double delta, const Vec3& v_rel, const Vec3& w_i = Vec3::Zero(),
                        const Vec3& w_j = Vec3::Zero()) {
    const double ri = 2e-3, rj = 3e-3, mi = 8.4e-5, mj = 2.8e-4;
    ContactState s;
    s.normal = Vec3::UnitZ();
    s.overlap = delta;
    s.radius_eff = ri * rj / (ri + rj);
    s.mass_eff = mi * mj / (mi + mj);
    s.lever_i = ri - delta / 2;
    s.lever_j = rj - delta / 2;
    s.relative_velocity = v_rel;
    s.omega_i = w_i;
    s.omega_j = w_j;
    s.rolling_rate = w_i - w_j;
    s.rolling_inertia = 1.4 * (mi * ri * ri) * (mj * rj * rj) / (mi * ri * ri + mj * rj * rj);
    return s;
}

TEST(ContactLaw, ElasticNormalForceIsHertzian) {
    const PairConstants pc = constants(1.0, 0.0, 0.0);
    EXPECT_EQ(pc.beta, 0.0);
    for (double delta : {1e-7, 1e-6, 1e-5}) {
        ContactHistory h;
        const ContactState s = pair_state(delta, Vec3(0, 0, -0.3));
        const ContactResponse r = HertzHistoryContact<NoRolling>::evaluate(pc, s, dt, {}, h);
        const double hertz = 4.0 / 3.0 * pc.youngs_eff * std::sqrt(s.radius_eff) * std::pow(delta, 1.5);
        EXPECT_NEAR(r.force_i.z(), hertz, 1e-12 * hertz);
        EXPECT_EQ(r.force_i.x(), 0.0);
        EXPECT_EQ(r.torque_i, Vec3::Zero());
    }
}

TEST(ContactLaw, NormalDashpotFollowsTheLiggghtsMapping) {
    const double e = 0.5;
    const PairConstants pc = constants(e, 0.0, 0.0);
    const double beta = std::log(e) / std::sqrt(std::log(e) * std::log(e) + std::numbers::pi * std::numbers::pi);
    EXPECT_DOUBLE_EQ(pc.beta, beta);
    const double delta = 1e-6, v_n = -0.3;  // approaching
    ContactHistory h;
    const ContactState s = pair_state(delta, Vec3(0, 0, v_n));
    const ContactResponse r = HertzHistoryContact<NoRolling>::evaluate(pc, s, dt, {}, h);
    const double sqrt_rd = std::sqrt(s.radius_eff * delta);
    const double k_n = 4.0 / 3.0 * pc.youngs_eff * sqrt_rd;
    const double gamma_n = -2.0 * std::sqrt(5.0 / 6.0) * beta * std::sqrt(2.0 * pc.youngs_eff * sqrt_rd * s.mass_eff);
    EXPECT_GT(gamma_n, 0.0);
    EXPECT_NEAR(r.force_i.z(), k_n * delta - gamma_n * v_n, 1e-12 * k_n * delta);
    // Receding fast at small overlap the force turns negative (limitForce off).
    const ContactState out = pair_state(1e-9, Vec3(0, 0, 1.0));
    EXPECT_LT(HertzHistoryContact<NoRolling>::evaluate(pc, out, dt, {}, h).force_i.z(), 0.0);
}

TEST(ContactLaw, StickingTangentialForceIsDampedSpringOnAccumulatedSlip) {
    const double e = 0.5, mu = 0.5;
    const PairConstants pc = constants(e, mu, 0.0);
    const double delta = 2e-6;
    const Vec3 v(0.01, 0.0, -0.02), w_i(0, 0, 0), w_j(0, 3.0, 0);
    ContactHistory h;
    h.shear_displacement = Vec3(1e-9, -2e-9, 0);
    const ContactState s = pair_state(delta, v, w_i, w_j);
    const ContactResponse r = HertzHistoryContact<NoRolling>::evaluate(pc, s, dt, {}, h);
    // slip = v_t + e_n x (c_i w_i + c_j w_j)
    const Vec3 slip = Vec3(v.x(), v.y(), 0) + Vec3::UnitZ().cross(s.lever_i * w_i + s.lever_j * w_j);
    const Vec3 xi = Vec3(1e-9, -2e-9, 0) + slip * dt;
    EXPECT_LT((h.shear_displacement - xi).norm(), 1e-20);
    const double k_t = 8.0 * pc.shear_eff * std::sqrt(s.radius_eff * delta);
    const double gamma_t = -2.0 * std::sqrt(5.0 / 6.0) * pc.beta * std::sqrt(k_t * s.mass_eff);
    const Vec3 f_t = -k_t * xi - gamma_t * slip;
    EXPECT_LT(f_t.norm(), mu * r.force_i.z());  // below the cap
    EXPECT_LT((Vec3(r.force_i.x(), r.force_i.y(), 0) - f_t).norm(), 1e-12 * f_t.norm());
    // Torques: tau_i = -c_i (e_n x F_t), tau_j = -c_j (e_n x F_t).
    const Vec3 lever_cross = Vec3::UnitZ().cross(f_t);
    EXPECT_LT((r.torque_i + s.lever_i * lever_cross).norm(), 1e-12 * r.torque_i.norm());
    EXPECT_LT((r.torque_j + s.lever_j * lever_cross).norm(), 1e-12 * r.torque_j.norm());
}

TEST(ContactLaw, SlidingForceSitsOnTheCoulombCapWithoutDampingAndShrinksTheSpring) {
    const double mu = 0.3;
    const PairConstants pc = constants(0.5, mu, 0.0);
    const double delta = 2e-6;
    ContactHistory h;
    h.shear_displacement = Vec3(3e-6, 4e-6, 0);  // far beyond the cap
    const Vec3 v(0.5, 0.2, -0.01);
    const ContactState s = pair_state(delta, v);
    const ContactResponse r = HertzHistoryContact<NoRolling>::evaluate(pc, s, dt, {}, h);
    const Vec3 f_t(r.force_i.x(), r.force_i.y(), 0);
    EXPECT_NEAR(f_t.norm(), mu * std::abs(r.force_i.z()), 1e-12 * f_t.norm());
    const double k_t = 8.0 * pc.shear_eff * std::sqrt(s.radius_eff * delta);
    EXPECT_NEAR(k_t * h.shear_displacement.norm(), mu * std::abs(r.force_i.z()), 1e-12 * f_t.norm());
    EXPECT_LT((f_t + k_t * h.shear_displacement).norm(), 1e-12 * f_t.norm());  // no dashpot
    // Direction: the stored displacement plus this step's slip, scaled.
    const Vec3 xi_raw = Vec3(3e-6, 4e-6, 0) + Vec3(v.x(), v.y(), 0) * dt;
    EXPECT_LT((h.shear_displacement.normalized() - xi_raw.normalized()).norm(), 1e-12);
}

TEST(ContactLaw, ShearDisplacementIsProjectedOntoTheTangentPlaneWithoutRescaling) {
    const PairConstants pc = constants(0.5, 10.0, 0.0);
    ContactHistory h;
    h.shear_displacement = Vec3(1e-8, 0, 1e-8);  // tilted off the tangent plane
    const ContactState s = pair_state(2e-6, Vec3::Zero());
    HertzHistoryContact<NoRolling>::evaluate(pc, s, dt, {}, h);
    EXPECT_EQ(h.shear_displacement, Vec3(1e-8, 0, 0));
}

TEST(ContactLaw, PairContactConservesLinearAndAngularMomentum) {
    const PairConstants pc = constants(0.5, 0.3, 0.05);
    ContactHistory h;
    h.shear_displacement = Vec3(1e-8, 3e-8, 0);
    h.rolling_torque = Vec3(1e-9, -2e-9, 0);
    const double delta = 3e-6;
    const ContactState s = pair_state(delta, Vec3(0.1, -0.05, -0.2), Vec3(1, 2, 3), Vec3(-2, 0.5, 1));
    const ContactResponse r = HertzHistoryContact<Epsd2Rolling>::evaluate(pc, s, dt, {}, h);
    // Centres: i at the origin, j at -(c_i + c_j) e_n; j gets -F. Total torque about the origin:
    const Vec3 x_j = -(s.lever_i + s.lever_j) * s.normal;
    const Vec3 total = r.torque_i + r.torque_j + x_j.cross(-r.force_i);
    EXPECT_LT(total.norm(), 1e-12 * (r.torque_i.norm() + r.torque_j.norm()));
}

TEST(ContactLaw, Epsd2RollingSpringAccumulatesAndCapsAtMuRFnR) {
    const double mu_r = 0.1;
    const PairConstants pc = constants(0.5, 0.5, mu_r);
    const double delta = 2e-6;
    const Vec3 w_i(4.0, 0.0, 7.0);  // the z part is twist and is ignored
    ContactHistory h;
    const ContactState s = pair_state(delta, Vec3::Zero(), w_i);
    const ContactResponse r = HertzHistoryContact<Epsd2Rolling>::evaluate(pc, s, dt, {}, h);
    const double k_t = 8.0 * pc.shear_eff * std::sqrt(s.radius_eff * delta);
    const Vec3 m = k_t * s.radius_eff * s.radius_eff * dt * Vec3(4.0, 0, 0);
    EXPECT_LT((h.rolling_torque - m).norm(), 1e-12 * m.norm());
    // tau_i -= M, tau_j += M (no tangential force here: no slip, no stored xi... except the
    // spin's slip, zero for w along x? e_n x (c_i w_i) is along y: remove it from the check).
    const Vec3 lever_cross = s.normal.cross(Vec3(r.force_i.x(), r.force_i.y(), 0));
    EXPECT_LT((r.torque_i - (-s.lever_i * lever_cross - m)).norm(), 1e-9 * m.norm());
    EXPECT_LT((r.torque_j - (-s.lever_j * lever_cross + m)).norm(), 1e-9 * m.norm());
    // Many steps later the torque sits on the cap mu_r |F_n| R*.
    for (int k = 0; k < 100000; ++k) HertzHistoryContact<Epsd2Rolling>::evaluate(pc, s, dt, {}, h);
    const double cap = mu_r * r.force_i.z() * s.radius_eff;
    EXPECT_NEAR(h.rolling_torque.norm(), cap, 1e-12 * cap);
    EXPECT_LT((h.rolling_torque.normalized() - Vec3::UnitX()).norm(), 1e-12);
}

TEST(ContactLaw, CdtRollingTorqueIsConstantAgainstTheRelativeRotation) {
    const double mu_r = 0.2;
    const PairConstants pc = constants(0.5, 0.5, mu_r);
    const double delta = 2e-6;
    ContactHistory h;
    const ContactState s = pair_state(delta, Vec3::Zero(), Vec3(0, 5.0, 1.0), Vec3(0, -1.0, 0));
    const ContactResponse r = HertzHistoryContact<CdtRolling>::evaluate(pc, s, dt, {}, h);
    const double k_n = 4.0 / 3.0 * pc.youngs_eff * std::sqrt(s.radius_eff * delta);
    const Vec3 m = mu_r * k_n * delta * s.radius_eff * Vec3::UnitY();  // w_t = (0, 6, 0)
    const Vec3 lever_cross = s.normal.cross(Vec3(r.force_i.x(), r.force_i.y(), 0));
    EXPECT_LT((r.torque_i - (-s.lever_i * lever_cross - m)).norm(), 1e-9 * m.norm());
    EXPECT_TRUE(h.rolling_torque.isZero(0));  // no history
    // Pure twist: no rolling torque.
    const ContactState twist = pair_state(delta, Vec3::Zero(), Vec3(0, 0, 5.0));
    ContactHistory fresh;
    const ContactResponse t = HertzHistoryContact<CdtRolling>::evaluate(pc, twist, dt, {}, fresh);
    EXPECT_TRUE(t.torque_i.isZero(0));
}

TEST(ContactLaw, EpsdRollingAddsItsDashpotOnlyBelowTheCap) {
    const double mu_r = 0.1, eta = 0.5;
    const PairConstants pc = constants(0.5, 0.5, mu_r);
    const double delta = 2e-6;
    RollingParameters rp;
    rp.epsd_viscous_damping = eta;
    const ContactState s = pair_state(delta, Vec3::Zero(), Vec3(0.5, 0, 0));
    ContactHistory h;
    const ContactResponse r = HertzHistoryContact<EpsdRolling>::evaluate(pc, s, dt, rp, h);
    const double k_n = 4.0 / 3.0 * pc.youngs_eff * std::sqrt(s.radius_eff * delta);
    const double k_r = 2.25 * k_n * mu_r * mu_r * s.radius_eff * s.radius_eff;
    const Vec3 spring = k_r * dt * Vec3(0.5, 0, 0);
    EXPECT_LT((h.rolling_torque - spring).norm(), 1e-12 * spring.norm());  // dashpot not stored
    const Vec3 m = spring + eta * 2.0 * std::sqrt(s.rolling_inertia * k_r) * Vec3(0.5, 0, 0);
    const Vec3 lever_cross = s.normal.cross(Vec3(r.force_i.x(), r.force_i.y(), 0));
    EXPECT_LT((r.torque_i - (-s.lever_i * lever_cross - m)).norm(), 1e-9 * m.norm());
    // On the cap: exactly the capped spring, no dashpot.
    h.rolling_torque = Vec3(1.0, 0, 0);
    const ContactResponse c = HertzHistoryContact<EpsdRolling>::evaluate(pc, s, dt, rp, h);
    const double cap = mu_r * std::abs(r.force_i.z()) * s.radius_eff;
    EXPECT_NEAR(h.rolling_torque.norm(), cap, 1e-12 * cap);
    const Vec3 lever_cross_c = s.normal.cross(Vec3(c.force_i.x(), c.force_i.y(), 0));
    EXPECT_LT((c.torque_i - (-s.lever_i * lever_cross_c - h.rolling_torque)).norm(), 1e-9 * cap);
}

}  // namespace
}  // namespace granary::dem
