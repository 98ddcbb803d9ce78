// The contact kernel over four or eight contacts at once (T = Pack4, Pack8) gives each contact
// the bits the one-contact kernel (T = double, and the Eigen interface) gives it; lanes::Vec3Of
// evaluates like Eigen::Vector3d.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <random>
#include <stdexcept>
#include <string>

#include "dem/contact_law.hpp"
#include "dem/kernel_lanes.hpp"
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

// The 15 numbers a contact gives (force_i, torque_i, torque_j, the shear and rolling
// histories), per lane of a pack of W contacts.
constexpr int kOutputs = 15;
template <int W>
using PackOutputs = double[kOutputs][W];

template <class P, int W, class Member>
[[gnu::always_inline]] inline P pack(const RandomContact (&c)[W], Member member) {
    alignas(64) double v[W];
    for (int l = 0; l < W; ++l) v[l] = member(c[l]);
    return lanes::load<P>(v);
}

#define PACK(expr) pack<P, W>(c, [](const RandomContact& x) { return x.expr; })
#define PACK_VEC(v) Vec3Of<P>{PACK(v.x), PACK(v.y), PACK(v.z)}

template <int W, class P>
[[gnu::always_inline]] inline void store(const Vec3Of<P>& v, int row, PackOutputs<W>& out) {
    for (int l = 0; l < W; ++l) {
        out[row][l] = lanes::lane(v.x, l);
        out[row + 1][l] = lanes::lane(v.y, l);
        out[row + 2][l] = lanes::lane(v.z, l);
    }
}

// W contacts through the kernel at once, as packs P: inlined into each caller below, so it
// is compiled for the caller's target (the baseline, AVX2 or AVX-512), as the engine's is.
// (Packs live only inside it: between functions of different targets they would change ABI.)
template <class Rolling, class P, int W = lanes::width<P>>
[[gnu::always_inline]] inline void evaluate_pack(const RandomContact (&c)[W], double dt, const RollingParameters& rp,
                                                 PackOutputs<W>& out) {
    const KernelConstantsOf<P> kc{PACK(kc.normal_stiffness_factor), PACK(kc.normal_dashpot_stiffness),
                                  PACK(kc.tangential_stiffness_factor), PACK(kc.damping_factor),
                                  PACK(kc.sliding_friction), PACK(kc.rolling_friction)};
    const ContactStateOf<P> s{PACK_VEC(s.normal),            PACK(s.overlap),     PACK(s.radius_eff),
                              PACK(s.mass_eff),              PACK(s.lever_i),     PACK(s.lever_j),
                              PACK_VEC(s.relative_velocity), PACK_VEC(s.omega_i), PACK_VEC(s.omega_j),
                              PACK_VEC(s.rolling_rate),      PACK(s.rolling_inertia)};
    ContactHistoryOf<P> h{PACK_VEC(h.shear_displacement), PACK_VEC(h.rolling_torque)};
    const ContactResponseOf<P> r = HertzHistoryContact<Rolling>::evaluate(kc, s, dt, rp, h);
    store<W>(r.force_i, 0, out);
    store<W>(r.torque_i, 3, out);
    store<W>(r.torque_j, 6, out);
    store<W>(h.shear_displacement, 9, out);
    store<W>(h.rolling_torque, 12, out);
}

#undef PACK
#undef PACK_VEC

template <class Rolling>
void evaluate_four(const RandomContact (&c)[4], double dt, const RollingParameters& rp, PackOutputs<4>& out) {
    evaluate_pack<Rolling, Pack4>(c, dt, rp, out);
}
#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
#define GRANARY_X86 1
template <class Rolling>
__attribute__((target("avx2"))) void evaluate_four_avx2(const RandomContact (&c)[4], double dt,
                                                        const RollingParameters& rp, PackOutputs<4>& out) {
    evaluate_pack<Rolling, Pack4>(c, dt, rp, out);
}
template <class Rolling>
__attribute__((target("avx512f,avx512dq"))) void evaluate_eight_avx512(const RandomContact (&c)[8], double dt,
                                                                       const RollingParameters& rp, PackOutputs<8>& out) {
    evaluate_pack<Rolling, lanes::Pack8>(c, dt, rp, out);
}
#endif

// Every lane of every pack has the bits of its contact through the one-contact kernel.
template <class Rolling, int W, class Evaluate>
void expect_lanes_match_single_contacts(Evaluate evaluate) {
    std::mt19937_64 g(11);
    const RollingParameters rp{0.3};
    const double dt = 1e-5;
    for (int n = 0; n < 2000; ++n) {
        RandomContact c[W];
        for (auto& x : c) x = random_contact(g);
        PackOutputs<W> out;
        evaluate(c, dt, rp, out);
        for (int l = 0; l < W; ++l) {
            ContactHistoryOf<double> hl = c[l].h;
            const ContactResponseOf<double> rl = HertzHistoryContact<Rolling>::evaluate(c[l].kc, c[l].s, dt, rp, hl);
            const double single[kOutputs] = {rl.force_i.x,  rl.force_i.y,  rl.force_i.z,  rl.torque_i.x,
                                             rl.torque_i.y, rl.torque_i.z, rl.torque_j.x, rl.torque_j.y,
                                             rl.torque_j.z, hl.shear_displacement.x, hl.shear_displacement.y,
                                             hl.shear_displacement.z, hl.rolling_torque.x, hl.rolling_torque.y,
                                             hl.rolling_torque.z};
            for (int q = 0; q < kOutputs; ++q)
                ASSERT_TRUE(same_bits(out[q][l], single[q]))
                    << W << " lanes, lane " << l << ", output " << q << ": " << out[q][l] << " vs " << single[q];
        }
    }
}

template <class Rolling>
void expect_four_lanes_match() {
    expect_lanes_match_single_contacts<Rolling, 4>(evaluate_four<Rolling>);
}

#ifdef GRANARY_X86
bool cpu_has_avx2() {
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx2");
}
bool cpu_has_avx512() {
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq");
}
#else
bool cpu_has_avx2() { return false; }
bool cpu_has_avx512() { return false; }
#endif

template <class Rolling>
void expect_four_lanes_match_in_avx2() {
    if (!cpu_has_avx2()) GTEST_SKIP() << "this CPU has no AVX2: the four-lane kernel is not run here";
#ifdef GRANARY_X86
    expect_lanes_match_single_contacts<Rolling, 4>(evaluate_four_avx2<Rolling>);
#endif
}

template <class Rolling>
void expect_eight_lanes_match_in_avx512() {
    if (!cpu_has_avx512()) GTEST_SKIP() << "this CPU has no AVX-512 (F and DQ): the eight-lane kernel is not run here";
#ifdef GRANARY_X86
    expect_lanes_match_single_contacts<Rolling, 8>(evaluate_eight_avx512<Rolling>);
#endif
}

TEST(ContactLanes, FourContactsPerPackGiveTheBitsOfOneAtATimeWithoutRolling) { expect_four_lanes_match<NoRolling>(); }
TEST(ContactLanes, FourContactsPerPackGiveTheBitsOfOneAtATimeWithEpsd2) { expect_four_lanes_match<Epsd2Rolling>(); }
TEST(ContactLanes, FourContactsPerPackGiveTheBitsOfOneAtATimeWithCdt) { expect_four_lanes_match<CdtRolling>(); }
TEST(ContactLanes, FourContactsPerPackGiveTheBitsOfOneAtATimeWithEpsd) { expect_four_lanes_match<EpsdRolling>(); }

// The same compiled as the engine compiles its kernels, for AVX2 and for AVX-512 (which has
// FMA, and -ffp-contract=off keeps it from fusing).
TEST(ContactLanes, FourContactsInAvx2GiveTheBitsOfOneAtATimeWithoutRolling) { expect_four_lanes_match_in_avx2<NoRolling>(); }
TEST(ContactLanes, FourContactsInAvx2GiveTheBitsOfOneAtATimeWithEpsd2) { expect_four_lanes_match_in_avx2<Epsd2Rolling>(); }
TEST(ContactLanes, FourContactsInAvx2GiveTheBitsOfOneAtATimeWithCdt) { expect_four_lanes_match_in_avx2<CdtRolling>(); }
TEST(ContactLanes, FourContactsInAvx2GiveTheBitsOfOneAtATimeWithEpsd) { expect_four_lanes_match_in_avx2<EpsdRolling>(); }
TEST(ContactLanes, EightContactsInAvx512GiveTheBitsOfOneAtATimeWithoutRolling) { expect_eight_lanes_match_in_avx512<NoRolling>(); }
TEST(ContactLanes, EightContactsInAvx512GiveTheBitsOfOneAtATimeWithEpsd2) { expect_eight_lanes_match_in_avx512<Epsd2Rolling>(); }
TEST(ContactLanes, EightContactsInAvx512GiveTheBitsOfOneAtATimeWithCdt) { expect_eight_lanes_match_in_avx512<CdtRolling>(); }
TEST(ContactLanes, EightContactsInAvx512GiveTheBitsOfOneAtATimeWithEpsd) { expect_eight_lanes_match_in_avx512<EpsdRolling>(); }

// The width the engine runs: the widest the CPU has, under a cap of 1, 4 or 8 (and nothing else).
TEST(ContactLanes, KernelWidthIsTheWidestTheCpuRunsUnderTheCap) {
    const int widest = cpu_has_avx512() ? 8 : cpu_has_avx2() ? 4 : 1;
    EXPECT_EQ(supported_kernel_lanes(), widest);
    for (int cap : {1, 4, 8}) {
        limit_kernel_lanes(cap);
        EXPECT_EQ(kernel_lanes(), std::min(cap, widest)) << "cap " << cap;
    }
    limit_kernel_lanes(0);
    EXPECT_THROW(limit_kernel_lanes(2), std::invalid_argument);
}

TEST(ContactLanes, AKernelWidthCapOtherThanOneFourOrEightIsRefusedNamingTheVariable) {
    EXPECT_EQ(parse_kernel_lanes("1"), 1);
    EXPECT_EQ(parse_kernel_lanes("4"), 4);
    EXPECT_EQ(parse_kernel_lanes("8"), 8);
    for (const char* bad : {"", "2", "16", "0", "4 ", "avx2", "-8"}) {
        try {
            parse_kernel_lanes(bad);
            ADD_FAILURE() << "'" << bad << "' accepted";
        } catch (const std::invalid_argument& e) {
            EXPECT_NE(std::string(e.what()).find("GRANARY_KERNEL_LANES"), std::string::npos) << e.what();
            EXPECT_NE(std::string(e.what()).find("1, 4 or 8"), std::string::npos) << e.what();
        }
    }
}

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
