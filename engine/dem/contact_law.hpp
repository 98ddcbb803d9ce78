#pragma once
// The contact force kernel: Hertz normal + Cundall-Strack history tangential + a rolling
// resistance sub-model, composed at compile time (shared/docs/contact-model.md is the spec).
// One kernel serves particle pairs and particle-wall contacts: a wall is a partner with
// infinite mass and radius (R* = R_i, m* = m_i, lever_j = 0, omega_j = 0).
#include <Eigen/Geometry>  // cross(): declared by Eigen/Core but defined here
#include <algorithm>
#include <cmath>

#include "dem/material.hpp"
#include "dem/vec3.hpp"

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

// ---- Normal: Hertz with the LIGGGHTS damping mapping ---------------------------------
struct HertzNormal {
    struct Result {
        double force;          // F_n, may be slightly negative at the end of unloading
        double stiffness;      // k_n = 4/3 Y* sqrt(R* delta)
        double tangential_stiffness;  // S_t = 8 G* sqrt(R* delta)
        double sqrt_radius_overlap;   // sqrt(R* delta)
    };
    static Result evaluate(const KernelConstants& kc, const ContactState& s, double v_n) {
        const double sqrt_rd = std::sqrt(s.radius_eff * s.overlap);
        const double s_n = kc.normal_dashpot_stiffness * sqrt_rd;
        const double k_n = kc.normal_stiffness_factor * sqrt_rd;
        const double gamma_n = kc.damping_factor * std::sqrt(s_n * s.mass_eff);  // -2 sqrt(5/6) beta sqrt(S_n m*)
        return {k_n * s.overlap - gamma_n * v_n, k_n, kc.tangential_stiffness_factor * sqrt_rd, sqrt_rd};
    }
};

// ---- Tangential: history spring with Coulomb cap --------------------------------------
struct HistoryTangential {
    // Updates xi and returns F_t acting on i.
    static Vec3 evaluate(const KernelConstants& kc, const ContactState& s,
                         const HertzNormal::Result& n, const Vec3& slip_velocity, double dt,
                         Vec3& xi) {
        xi += slip_velocity * dt;
        xi -= xi.dot(s.normal) * s.normal;
        const double k_t = n.tangential_stiffness;
        const double cap = kc.pc.sliding_friction * std::abs(n.force);
        const double spring = k_t * xi.norm();
        // Without a branch (the sticking/sliding pattern is unpredictable): both outcomes are
        // computed and one selected; a factor 1 leaves xi unchanged, a damping 0 adds nothing.
        const bool sliding = spring > cap;
        const double shrink_if_sliding = cap / spring;
        const double shrink = sliding ? shrink_if_sliding : 1.0;
        const double gamma_t_if_sticking = kc.damping_factor * std::sqrt(k_t * s.mass_eff);
        const double gamma_t = sliding ? 0.0 : gamma_t_if_sticking;
        // Gross sliding: force on the cone, no damping; xi shrinks onto the cap.
        xi *= shrink;
        return -k_t * xi - gamma_t * slip_velocity;
    }
};

// ---- Rolling resistance sub-models: each returns M, applied as tau_i -= M, tau_j += M --
inline Vec3 remove_twist(const Vec3& w, const Vec3& n) { return w - w.dot(n) * n; }

inline void cap_torque(Vec3& m, double cap) {
    const double norm = m.norm();
    const double scale_if_capped = cap / norm;
    m *= norm > cap ? scale_if_capped : 1.0;  // branch-free (see HistoryTangential)
}

struct NoRolling {
    static Vec3 torque(const KernelConstants&, const ContactState&, const HertzNormal::Result&,
                       double, const RollingParameters&, Vec3&) {
        return Vec3::Zero();
    }
};

// Elastic-plastic spring, no dashpot (the thesis model).
struct Epsd2Rolling {
    static Vec3 torque(const KernelConstants& kc, const ContactState& s, const HertzNormal::Result& n,
                       double dt, const RollingParameters&, Vec3& m) {
        const Vec3 w_t = remove_twist(s.rolling_rate, s.normal);
        const double k_r = n.tangential_stiffness * s.radius_eff * s.radius_eff;
        m += k_r * dt * w_t;
        cap_torque(m, kc.pc.rolling_friction * std::abs(n.force) * s.radius_eff);
        return m;
    }
};

// Constant directional torque against the relative rotation, no history.
struct CdtRolling {
    static Vec3 torque(const KernelConstants& kc, const ContactState& s, const HertzNormal::Result& n,
                       double, const RollingParameters&, Vec3&) {
        const Vec3 w_t = remove_twist(s.rolling_rate, s.normal);
        const double w = w_t.norm();
        if (w == 0.0) return Vec3::Zero();
        return (kc.pc.rolling_friction * n.stiffness * s.overlap * s.radius_eff / w) * w_t;
    }
};

// Elastic-plastic spring with a dashpot below the cap.
struct EpsdRolling {
    static Vec3 torque(const KernelConstants& kc, const ContactState& s, const HertzNormal::Result& n,
                       double dt, const RollingParameters& p, Vec3& m) {
        const Vec3 w_t = remove_twist(s.rolling_rate, s.normal);
        const double r2 = s.radius_eff * s.radius_eff;
        const double k_r = 2.25 * n.stiffness * kc.pc.rolling_friction * kc.pc.rolling_friction * r2;
        m += k_r * dt * w_t;
        const double cap = kc.pc.rolling_friction * std::abs(n.force) * s.radius_eff;
        const double norm = m.norm();
        if (norm > cap) {
            m *= cap / norm;
            return m;
        }
        return m + p.epsd_viscous_damping * 2.0 * std::sqrt(s.rolling_inertia * k_r) * w_t;
    }
};

// ---- The kernel --------------------------------------------------------------------------
template <class Rolling>
struct HertzHistoryContact {
    [[gnu::always_inline]] static ContactResponse evaluate(const KernelConstants& kc, const ContactState& s,
                                                           double dt, const RollingParameters& rp,
                                                           ContactHistory& h) {
        const Vec3& e_n = s.normal;
        const double v_n = s.relative_velocity.dot(e_n);
        const HertzNormal::Result normal = HertzNormal::evaluate(kc, s, v_n);

        const Vec3 v_t = s.relative_velocity - v_n * e_n;
        const Vec3 slip = v_t + e_n.cross(s.lever_i * s.omega_i + s.lever_j * s.omega_j);
        const Vec3 f_t =
            HistoryTangential::evaluate(kc, s, normal, slip, dt, h.shear_displacement);
        const Vec3 m_roll = Rolling::torque(kc, s, normal, dt, rp, h.rolling_torque);

        const Vec3 lever_cross = e_n.cross(f_t);
        return {normal.force * e_n + f_t, -s.lever_i * lever_cross - m_roll,
                -s.lever_j * lever_cross + m_roll};
    }
    // Convenience (tests, one-off contacts): derives the kernel constants on each call.
    static ContactResponse evaluate(const PairConstants& pc, const ContactState& s, double dt,
                                    const RollingParameters& rp, ContactHistory& h) {
        return evaluate(KernelConstants(pc), s, dt, rp, h);
    }
};

}  // namespace granary::dem
