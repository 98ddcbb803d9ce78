#pragma once
// Helpers shared by the DEM validation tests (tests/dem/test_chung_ooi.cpp, test_energy.cpp,
// test_rolling.cpp ...): single-impact drivers that step a System through one contact and
// record what the benchmarks ask for.
#include <cmath>
#include <cstdio>
#include <functional>
#include <memory>
#include <numbers>

#include "dem/rng.hpp"
#include "dem/system.hpp"

namespace granary::dem::test {

inline double sphere_mass(double radius, double density) {
    return density * 4.0 / 3.0 * std::numbers::pi * radius * radius * radius;
}

// Closed-form elastic Hertz impact (validation.md, Chung & Ooi): v = relative approach speed.
struct HertzImpact {
    double max_overlap, max_force, contact_time;
};
inline HertzImpact hertz_impact(double youngs_eff, double radius_eff, double mass_eff, double v) {
    HertzImpact h;
    h.max_overlap = std::pow(15.0 * mass_eff * v * v / (16.0 * youngs_eff * std::sqrt(radius_eff)), 0.4);
    h.max_force = 4.0 / 3.0 * youngs_eff * std::sqrt(radius_eff) * std::pow(h.max_overlap, 1.5);
    h.contact_time =
        2.868 * std::pow(mass_eff * mass_eff / (radius_eff * youngs_eff * youngs_eff * v), 0.2);
    return h;
}

// What one contact did, measured by stepping the system until the contact has opened again.
struct ContactRecord {
    double contact_time = 0.0;  // interpolated from the overlap's sign changes
    double max_overlap = 0.0;
    double max_force = 0.0;     // |force on the observed particle| (gravity must be 0)
    long long steps_in_contact = 0;
    bool completed = false;
};

// Steps `sys` until `overlap()` has turned positive and then negative again (or max_steps).
// `force()` is sampled after each step.
inline ContactRecord run_one_contact(System& sys, const std::function<double()>& overlap,
                                     const std::function<double()>& force, long long max_steps) {
    ContactRecord r;
    const double dt = sys.settings().time_step_s;
    double prev = overlap();
    double t_start = -1.0;
    for (long long s = 0; s < max_steps; ++s) {
        sys.step();
        const double d = overlap();
        if (d > 0.0) {
            if (t_start < 0.0) t_start = sys.time() - dt * d / (d - prev);  // linear crossing
            ++r.steps_in_contact;
            r.max_overlap = std::max(r.max_overlap, d);
            r.max_force = std::max(r.max_force, force());
        } else if (t_start >= 0.0) {
            const double t_end = sys.time() - dt + dt * prev / (prev - d);
            r.contact_time = t_end - t_start;
            r.completed = true;
            return r;
        }
        prev = d;
    }
    return r;
}

inline double relative_error(double measured, double reference) {
    return std::abs(measured - reference) / std::abs(reference);
}

// An open-topped box of five rigid planes (floor z = 0, sides x, y = 0 and = side) and a
// jittered lattice of polydisperse spheres above the floor, all at rest. Soft (5e6 Pa) so that
// dt = 2e-5 s resolves the contacts (Rayleigh time of the 1.5 mm grains: 1.8e-4 s).
struct BoxSpec {
    int count = 1000;
    double side = 0.06;             // [m]
    double radius_min = 1.5e-3, radius_max = 2.5e-3;
    double restitution = 0.3, friction = 0.5, rolling_friction = 0.1;
    std::uint64_t seed = 7;
};

inline SystemSettings box_settings() {
    SystemSettings s;
    s.time_step_s = 2e-5;
    s.skin_m = 5e-4;
    s.rolling = RollingModel::epsd2;
    return s;
}

// Materials and walls only: what a restarted System must set up again before load().
inline void add_box_materials_and_walls(System& sys, const BoxSpec& b) {
    const int grain = sys.materials.add_type("grain", {5e6, 0.25, 2500});
    const int steel = sys.materials.add_type("steel", {1e20, 0.3, 7800});
    sys.materials.set_pair(grain, grain, {b.restitution, b.friction, b.rolling_friction});
    sys.materials.set_pair(grain, steel, {b.restitution, b.friction, b.rolling_friction});
    const double L = b.side;
    sys.add_wall(std::make_unique<PlaneWall>(steel, "floor", Vec3::Zero(), Vec3::UnitZ(), false));
    sys.add_wall(std::make_unique<PlaneWall>(steel, "x-", Vec3::Zero(), Vec3::UnitX(), false));
    sys.add_wall(std::make_unique<PlaneWall>(steel, "x+", Vec3(L, 0, 0), -Vec3::UnitX(), false));
    sys.add_wall(std::make_unique<PlaneWall>(steel, "y-", Vec3::Zero(), Vec3::UnitY(), false));
    sys.add_wall(std::make_unique<PlaneWall>(steel, "y+", Vec3(0, L, 0), -Vec3::UnitY(), false));
}

inline void add_box_particles(System& sys, const BoxSpec& b) {
    Rng rng(b.seed);
    const double pitch = 2.0 * b.radius_max * 1.05;
    const int per_row = static_cast<int>((b.side - 2 * b.radius_max) / pitch);
    for (int k = 0; k < b.count; ++k) {
        const int ix = k % per_row, iy = (k / per_row) % per_row, iz = k / (per_row * per_row);
        const double jitter = 0.02 * b.radius_max;
        const Vec3 x(b.radius_max * 1.05 + pitch * (ix + 0.5) + rng.uniform(-jitter, jitter),
                     b.radius_max * 1.05 + pitch * (iy + 0.5) + rng.uniform(-jitter, jitter),
                     b.radius_max * 1.05 + pitch * iz);
        sys.add_particle(x, Vec3::Zero(), rng.uniform(b.radius_min, b.radius_max), 0);
    }
}

// A System with `settings`, the box's materials, walls and particles.
inline std::unique_ptr<System> make_box(const SystemSettings& settings, const BoxSpec& b) {
    auto sys = std::make_unique<System>(settings);
    add_box_materials_and_walls(*sys, b);
    add_box_particles(*sys, b);
    return sys;
}

}  // namespace granary::dem::test
