#pragma once
// The contact force kernel: Hertz normal + Cundall-Strack history tangential + a rolling
// resistance sub-model, composed at compile time (shared/docs/contact-model.md is the spec).
// One kernel serves particle pairs and particle-wall contacts: a wall is a partner with
// infinite mass and radius (R* = R_i, m* = m_i, lever_j = 0, omega_j = 0).
#include <Eigen/Geometry>  // cross(): declared by Eigen/Core but defined here
#include <algorithm>
#include <cmath>

#include "dem/lanes.hpp"
#include "dem/material.hpp"
#include "dem/vec3.hpp"

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"  // see lanes.hpp

namespace granary::dem {

enum class RollingModel { none, epsd2, cdt, epsd };

// State a contact carries from step to step. Reset when the contact opens.
struct ContactHistory {
    Vec3 shear_displacement = Vec3::Zero();  // xi [m]
    Vec3 rolling_torque = Vec3::Zero();      // M [N m] (epsd2, epsd)
    bool empty() const { return shear_displacement.isZero(0) && rolling_torque.isZero(0); }
};

// Geometry and kinematics of one contact, seen from particle i; j is the partner.
struct ContactState {
    Vec3 normal;              // e_n, unit, from j to i
    double overlap;           // delta > 0 [m]
    double radius_eff;        // R*
    double mass_eff;          // m*
    double lever_i, lever_j;  // c = R - delta/2 (lever_j = 0 at a wall)
    Vec3 relative_velocity;   // v_i - v_j (half-step velocities)
    Vec3 omega_i, omega_j;    // omega_j = 0 at a wall
    Vec3 rolling_rate;        // pair: w_i - w_j; wall: w_i (R_i - delta/2)/(R_i - delta)
    double rolling_inertia;   // I_r, used by epsd only
};

// Forces and torques: i gets force_i and torque_i, j gets -force_i and torque_j.
struct ContactResponse {
    Vec3 force_i;
    Vec3 torque_i;
    Vec3 torque_j;
};

struct RollingParameters {
    double epsd_viscous_damping = 0.0;  // eta_r (epsd)
};

// Per type pair constants of the kernel: the products of PairConstants that do not depend on the
// contact, factored out exactly as the expressions below group them (the same bits).
struct KernelConstants {
    PairConstants pc;
    double normal_stiffness_factor = 0.0;      // 4/3 Y*  (k_n = this sqrt(R* delta))
    double normal_dashpot_stiffness = 0.0;     // 2 Y*    (S_n = this sqrt(R* delta))
    double tangential_stiffness_factor = 0.0;  // 8 G*    (k_t = this sqrt(R* delta))
    double damping_factor = 0.0;               // -2 sqrt(5/6) beta >= 0
    KernelConstants() = default;
    explicit KernelConstants(const PairConstants& c)
        : pc(c),
          normal_stiffness_factor((4.0 / 3.0) * c.youngs_eff),
          normal_dashpot_stiffness(2.0 * c.youngs_eff),
          tangential_stiffness_factor(8.0 * c.shear_eff),
          damping_factor(-1.8257418583505538 * c.beta) {}  // 2 sqrt(5/6)
};

// ---- The kernel over a number type T (lanes.hpp): double, or a pack of 4 or 8 contacts ---
// The Eigen-typed structs above are the kernel's interface for one contact; these are the same
// quantities with every scalar a T.
template <class T>
struct ContactStateOf {
    lanes::Vec3Of<T> normal;
    T overlap, radius_eff, mass_eff, lever_i, lever_j;
    lanes::Vec3Of<T> relative_velocity, omega_i, omega_j, rolling_rate;
    T rolling_inertia;
};

template <class T>
struct ContactHistoryOf {
    lanes::Vec3Of<T> shear_displacement, rolling_torque;
};

template <class T>
struct ContactResponseOf {
    lanes::Vec3Of<T> force_i, torque_i, torque_j;
};

// The KernelConstants the kernel reads, per contact (in a pack, per lane).
template <class T>
struct KernelConstantsOf {
    T normal_stiffness_factor, normal_dashpot_stiffness, tangential_stiffness_factor, damping_factor;
    T sliding_friction, rolling_friction;
};

inline KernelConstantsOf<double> kernel_constants_of(const KernelConstants& kc) {
    return {kc.normal_stiffness_factor, kc.normal_dashpot_stiffness, kc.tangential_stiffness_factor,
            kc.damping_factor, kc.pc.sliding_friction, kc.pc.rolling_friction};
}

// ---- Normal: Hertz with the LIGGGHTS damping mapping ---------------------------------
struct HertzNormal {
    template <class T>
    struct Result {
        T force;                 // F_n, may be slightly negative at the end of unloading
        T stiffness;             // k_n = 4/3 Y* sqrt(R* delta)
        T tangential_stiffness;  // S_t = 8 G* sqrt(R* delta)
    };
    template <class T>
    [[gnu::always_inline]] static Result<T> evaluate(const KernelConstantsOf<T>& kc, const ContactStateOf<T>& s, T v_n) {
        const T sqrt_rd = lanes::sqrt(s.radius_eff * s.overlap);
        const T s_n = kc.normal_dashpot_stiffness * sqrt_rd;
        const T k_n = kc.normal_stiffness_factor * sqrt_rd;
        const T gamma_n = kc.damping_factor * lanes::sqrt(s_n * s.mass_eff);  // -2 sqrt(5/6) beta sqrt(S_n m*)
        return {k_n * s.overlap - gamma_n * v_n, k_n, kc.tangential_stiffness_factor * sqrt_rd};
    }
};

// ---- Tangential: history spring with Coulomb cap --------------------------------------
struct HistoryTangential {
    // Updates xi and returns F_t acting on i.
    template <class T>
    [[gnu::always_inline]] static lanes::Vec3Of<T> evaluate(const KernelConstantsOf<T>& kc, const ContactStateOf<T>& s,
                                                            const HertzNormal::Result<T>& n,
                                                            const lanes::Vec3Of<T>& slip_velocity, double dt,
                                                            lanes::Vec3Of<T>& xi) {
        xi += slip_velocity * dt;
        xi -= lanes::dot(xi, s.normal) * s.normal;
        const T k_t = n.tangential_stiffness;
        const T cap = kc.sliding_friction * lanes::abs(n.force);
        const T spring = k_t * lanes::norm(xi);
        // Without a branch (the sticking/sliding pattern is unpredictable, and lanes differ):
        // both outcomes are computed and one selected; a factor 1 leaves xi unchanged, a
        // damping 0 adds nothing. Gross sliding: force on the cone, no damping; xi shrinks
        // onto the cap.
        const auto sliding = spring > cap;
        const T shrink = lanes::select(sliding, cap / spring, T{} + 1.0);
        const T gamma_t = lanes::select(sliding, T{}, kc.damping_factor * lanes::sqrt(k_t * s.mass_eff));
        xi *= shrink;
        return -k_t * xi - gamma_t * slip_velocity;
    }
};

// ---- Rolling resistance sub-models: each returns M, applied as tau_i -= M, tau_j += M --
template <class T>
[[gnu::always_inline]] inline lanes::Vec3Of<T> remove_twist(const lanes::Vec3Of<T>& w, const lanes::Vec3Of<T>& n) {
    return w - lanes::dot(w, n) * n;
}

// Scales m onto |m| = cap where it is longer; returns whether it was.
template <class T>
[[gnu::always_inline]] inline auto cap_torque(lanes::Vec3Of<T>& m, T cap) {
    const T norm = lanes::norm(m);
    const auto capped = norm > cap;
    m *= lanes::select(capped, cap / norm, T{} + 1.0);
    return capped;
}

struct NoRolling {
    template <class T>
    [[gnu::always_inline]] static lanes::Vec3Of<T> torque(const KernelConstantsOf<T>&, const ContactStateOf<T>&,
                                                          const HertzNormal::Result<T>&, double,
                                                          const RollingParameters&, lanes::Vec3Of<T>&) {
        return lanes::Vec3Of<T>::zero();
    }
};

// Elastic-plastic spring, no dashpot (the thesis model).
struct Epsd2Rolling {
    template <class T>
    [[gnu::always_inline]] static lanes::Vec3Of<T> torque(const KernelConstantsOf<T>& kc, const ContactStateOf<T>& s,
                                                          const HertzNormal::Result<T>& n, double dt,
                                                          const RollingParameters&, lanes::Vec3Of<T>& m) {
        const lanes::Vec3Of<T> w_t = remove_twist(s.rolling_rate, s.normal);
        const T k_r = n.tangential_stiffness * s.radius_eff * s.radius_eff;
        m += (k_r * dt) * w_t;
        cap_torque(m, kc.rolling_friction * lanes::abs(n.force) * s.radius_eff);
        return m;
    }
};

// Constant directional torque against the relative rotation, no history.
struct CdtRolling {
    template <class T>
    [[gnu::always_inline]] static lanes::Vec3Of<T> torque(const KernelConstantsOf<T>& kc, const ContactStateOf<T>& s,
                                                          const HertzNormal::Result<T>& n, double,
                                                          const RollingParameters&, lanes::Vec3Of<T>&) {
        const lanes::Vec3Of<T> w_t = remove_twist(s.rolling_rate, s.normal);
        const T w = lanes::norm(w_t);
        const T magnitude = kc.rolling_friction * n.stiffness * s.overlap * s.radius_eff / w;
        return lanes::select(w == 0.0, T{}, magnitude) * w_t;  // no rotation, no torque
    }
};

// Elastic-plastic spring with a dashpot below the cap.
struct EpsdRolling {
    template <class T>
    [[gnu::always_inline]] static lanes::Vec3Of<T> torque(const KernelConstantsOf<T>& kc, const ContactStateOf<T>& s,
                                                          const HertzNormal::Result<T>& n, double dt,
                                                          const RollingParameters& p, lanes::Vec3Of<T>& m) {
        const lanes::Vec3Of<T> w_t = remove_twist(s.rolling_rate, s.normal);
        const T r2 = s.radius_eff * s.radius_eff;
        const T k_r = 2.25 * n.stiffness * kc.rolling_friction * kc.rolling_friction * r2;
        m += (k_r * dt) * w_t;
        const auto capped = cap_torque(m, kc.rolling_friction * lanes::abs(n.force) * s.radius_eff);
        const lanes::Vec3Of<T> damped = m + (p.epsd_viscous_damping * 2.0 * lanes::sqrt(s.rolling_inertia * k_r)) * w_t;
        return {lanes::select(capped, m.x, damped.x), lanes::select(capped, m.y, damped.y),
                lanes::select(capped, m.z, damped.z)};  // at the cap: plastic, no dashpot
    }
};

// ---- The kernel --------------------------------------------------------------------------
template <class Rolling>
struct HertzHistoryContact {
    template <class T>
    [[gnu::always_inline]] static ContactResponseOf<T> evaluate(const KernelConstantsOf<T>& kc, const ContactStateOf<T>& s,
                                                                double dt, const RollingParameters& rp,
                                                                ContactHistoryOf<T>& h) {
        using lanes::cross;
        const lanes::Vec3Of<T>& e_n = s.normal;
        const T v_n = lanes::dot(s.relative_velocity, e_n);
        const HertzNormal::Result<T> normal = HertzNormal::evaluate(kc, s, v_n);

        const lanes::Vec3Of<T> v_t = s.relative_velocity - v_n * e_n;
        const lanes::Vec3Of<T> slip = v_t + cross(e_n, s.lever_i * s.omega_i + s.lever_j * s.omega_j);
        const lanes::Vec3Of<T> f_t = HistoryTangential::evaluate(kc, s, normal, slip, dt, h.shear_displacement);
        const lanes::Vec3Of<T> m_roll = Rolling::torque(kc, s, normal, dt, rp, h.rolling_torque);

        const lanes::Vec3Of<T> lever_cross = cross(e_n, f_t);
        return {normal.force * e_n + f_t, -s.lever_i * lever_cross - m_roll, -s.lever_j * lever_cross + m_roll};
    }

    // One contact in Eigen types (walls, tests).
    static ContactResponse evaluate(const KernelConstants& kc, const ContactState& s, double dt,
                                    const RollingParameters& rp, ContactHistory& h) {
        using lanes::of;
        const ContactStateOf<double> sd{of(s.normal),  s.overlap,         s.radius_eff,   s.mass_eff,
                                        s.lever_i,     s.lever_j,         of(s.relative_velocity),
                                        of(s.omega_i), of(s.omega_j),     of(s.rolling_rate), s.rolling_inertia};
        ContactHistoryOf<double> hd{of(h.shear_displacement), of(h.rolling_torque)};
        const ContactResponseOf<double> r = evaluate(kernel_constants_of(kc), sd, dt, rp, hd);
        h.shear_displacement = lanes::eigen(hd.shear_displacement);
        h.rolling_torque = lanes::eigen(hd.rolling_torque);
        return {lanes::eigen(r.force_i), lanes::eigen(r.torque_i), lanes::eigen(r.torque_j)};
    }
    // Convenience (tests, one-off contacts): derives the kernel constants on each call.
    static ContactResponse evaluate(const PairConstants& pc, const ContactState& s, double dt,
                                    const RollingParameters& rp, ContactHistory& h) {
        return evaluate(KernelConstants(pc), s, dt, rp, h);
    }
};

}  // namespace granary::dem

#pragma GCC diagnostic pop
