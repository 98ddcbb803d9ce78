// The contact kernel over four contacts at once (T = Pack4) gives each contact the bits the
// one-contact kernel (T = double, and the Eigen interface) gives it; lanes::Vec3Of evaluates
// like Eigen::Vector3d.
#include <gtest/gtest.h>

#include <cstring>
#include <random>

#include "dem/contact_law.hpp"
#include "dem/material.hpp"

#pragma GCC diagnostic ignored "-Wpsabi"  // packs built and passed by inlined helpers only

namespace granary::dem {
namespace {

using lanes::Pack4;
using lanes::Vec3Of;

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

Vec3 random_vec(std::mt19937_64& g, double scale) {
    std::uniform_real_distribution<double> u(-scale, scale);
    return {u(g), u(g), u(g)};
}

TEST(ContactLanes, Vec3OfDotCrossAndNormEvaluateLikeEigen) {
    std::mt19937_64 g(7);
    for (int n = 0; n < 10000; ++n) {
        const Vec3 a = random_vec(g, 1e-2), b = random_vec(g, 3.0);
        EXPECT_TRUE(same_bits(lanes::dot(lanes::of(a), lanes::of(b)), a.dot(b)));
        EXPECT_TRUE(same_bits(lanes::norm(lanes::of(a)), a.norm()));
        const Vec3 c = lanes::eigen(lanes::cross(lanes::of(a), lanes::of(b))), e = a.cross(b);
        for (int k = 0; k < 3; ++k) EXPECT_TRUE(same_bits(c[k], e[k]));
    }
}

// Random contacts, some sticking and some sliding, rolling torques below and at their caps.
struct RandomContact {
    KernelConstantsOf<double> kc;
    ContactStateOf<double> s;
    ContactHistoryOf<double> h;
};

RandomContact random_contact(std::mt19937_64& g) {
    MaterialTable t;
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const int a = t.add_type("a", {5e6 + 1e8 * u(g), 0.2 + 0.2 * u(g), 1000 + 2000 * u(g)});
    const int b = t.add_type("b", {5e6 + 1e8 * u(g), 0.2 + 0.2 * u(g), 1000 + 2000 * u(g)});
    t.set_pair(a, b, {0.1 + 0.8 * u(g), u(g), u(g)});
    RandomContact c;
    c.kc = kernel_constants_of(KernelConstants(t.pair(a, b)));
    const double ri = 1e-3 + 2e-3 * u(g), rj = 1e-3 + 2e-3 * u(g), delta = 1e-5 * u(g) + 1e-9;
    Vec3 n = random_vec(g, 1.0);
    n.normalize();
    c.s.normal = lanes::of(n);
    c.s.overlap = delta;
    c.s.radius_eff = ri * rj / (ri + rj);
    c.s.mass_eff = 1e-5 * (0.5 + u(g));
    c.s.lever_i = ri - 0.5 * delta;
    c.s.lever_j = rj - 0.5 * delta;
    c.s.relative_velocity = lanes::of(random_vec(g, 0.5));
    c.s.omega_i = lanes::of(random_vec(g, 50.0));
    c.s.omega_j = lanes::of(random_vec(g, 50.0));
    c.s.rolling_rate = c.s.omega_i - c.s.omega_j;
    c.s.rolling_inertia = 1e-12 * (0.5 + u(g));
    c.h = {lanes::of(random_vec(g, u(g) < 0.5 ? 1e-7 : 1e-4)), lanes::of(random_vec(g, u(g) < 0.5 ? 1e-9 : 1e-4))};
    return c;
}

template <class Member>
Pack4 pack(const RandomContact (&c)[4], Member member) {
    return Pack4{member(c[0]), member(c[1]), member(c[2]), member(c[3])};
}

#define PACK(expr) pack(c, [](const RandomContact& x) { return x.expr; })
#define PACK_VEC(v) Vec3Of<Pack4>{PACK(v.x), PACK(v.y), PACK(v.z)}

template <class Rolling>
void expect_lanes_match_single_contacts() {
    std::mt19937_64 g(11);
    const RollingParameters rp{0.3};
    const double dt = 1e-5;
    for (int n = 0; n < 2000; ++n) {
        RandomContact c[4];
        for (auto& x : c) x = random_contact(g);
        const KernelConstantsOf<Pack4> kc{PACK(kc.normal_stiffness_factor), PACK(kc.normal_dashpot_stiffness),
                                          PACK(kc.tangential_stiffness_factor), PACK(kc.damping_factor),
                                          PACK(kc.sliding_friction), PACK(kc.rolling_friction)};
        const ContactStateOf<Pack4> s{PACK_VEC(s.normal),        PACK(s.overlap),         PACK(s.radius_eff),
                                      PACK(s.mass_eff),          PACK(s.lever_i),         PACK(s.lever_j),
                                      PACK_VEC(s.relative_velocity), PACK_VEC(s.omega_i), PACK_VEC(s.omega_j),
                                      PACK_VEC(s.rolling_rate),  PACK(s.rolling_inertia)};
        ContactHistoryOf<Pack4> h{PACK_VEC(h.shear_displacement), PACK_VEC(h.rolling_torque)};
        const ContactResponseOf<Pack4> r = HertzHistoryContact<Rolling>::evaluate(kc, s, dt, rp, h);
        for (int l = 0; l < 4; ++l) {
            ContactHistoryOf<double> hl = c[l].h;
            const ContactResponseOf<double> rl = HertzHistoryContact<Rolling>::evaluate(c[l].kc, c[l].s, dt, rp, hl);
            const double pairs[][2] = {{r.force_i.x[l], rl.force_i.x},   {r.force_i.y[l], rl.force_i.y},
                                       {r.force_i.z[l], rl.force_i.z},   {r.torque_i.x[l], rl.torque_i.x},
                                       {r.torque_i.y[l], rl.torque_i.y}, {r.torque_i.z[l], rl.torque_i.z},
                                       {r.torque_j.x[l], rl.torque_j.x}, {r.torque_j.z[l], rl.torque_j.z},
                                       {h.shear_displacement.x[l], hl.shear_displacement.x},
                                       {h.shear_displacement.z[l], hl.shear_displacement.z},
                                       {h.rolling_torque.y[l], hl.rolling_torque.y}};
            for (const auto& p : pairs) ASSERT_TRUE(same_bits(p[0], p[1])) << "lane " << l << ": " << p[0] << " vs " << p[1];
        }
    }
}

TEST(ContactLanes, FourContactsPerPackGiveTheBitsOfOneAtATimeWithoutRolling) { expect_lanes_match_single_contacts<NoRolling>(); }
TEST(ContactLanes, FourContactsPerPackGiveTheBitsOfOneAtATimeWithEpsd2) { expect_lanes_match_single_contacts<Epsd2Rolling>(); }
TEST(ContactLanes, FourContactsPerPackGiveTheBitsOfOneAtATimeWithCdt) { expect_lanes_match_single_contacts<CdtRolling>(); }
TEST(ContactLanes, FourContactsPerPackGiveTheBitsOfOneAtATimeWithEpsd) { expect_lanes_match_single_contacts<EpsdRolling>(); }

// The Eigen interface (walls, tests) is the one-contact kernel.
TEST(ContactLanes, EigenInterfaceIsTheOneContactKernel) {
    std::mt19937_64 g(3);
    for (int n = 0; n < 1000; ++n) {
        RandomContact c = random_contact(g);
        MaterialTable t;
        const int a = t.add_type("a", {5e7, 0.3, 2500});
        t.set_pair(a, a, {0.5, 0.4, 0.3});
        const KernelConstants kc(t.pair(a, a));
        c.kc = kernel_constants_of(kc);
        ContactState s;
        s.normal = lanes::eigen(c.s.normal);
        s.overlap = c.s.overlap;
        s.radius_eff = c.s.radius_eff;
        s.mass_eff = c.s.mass_eff;
        s.lever_i = c.s.lever_i;
        s.lever_j = c.s.lever_j;
        s.relative_velocity = lanes::eigen(c.s.relative_velocity);
        s.omega_i = lanes::eigen(c.s.omega_i);
        s.omega_j = lanes::eigen(c.s.omega_j);
        s.rolling_rate = lanes::eigen(c.s.rolling_rate);
        s.rolling_inertia = c.s.rolling_inertia;
        ContactHistory h{lanes::eigen(c.h.shear_displacement), lanes::eigen(c.h.rolling_torque)};
        const ContactResponse r = HertzHistoryContact<Epsd2Rolling>::evaluate(kc, s, 1e-5, {}, h);
        const ContactResponseOf<double> rd = HertzHistoryContact<Epsd2Rolling>::evaluate(c.kc, c.s, 1e-5, {}, c.h);
        for (int k = 0; k < 3; ++k) {
            EXPECT_TRUE(same_bits(r.force_i[k], lanes::eigen(rd.force_i)[k]));
            EXPECT_TRUE(same_bits(r.torque_j[k], lanes::eigen(rd.torque_j)[k]));
            EXPECT_TRUE(same_bits(h.shear_displacement[k], lanes::eigen(c.h.shear_displacement)[k]));
        }
    }
}

}  // namespace
}  // namespace granary::dem
