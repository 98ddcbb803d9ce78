#include "dem/rigid_clumps.hpp"

#include <array>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "dem/soa_arrays.hpp"

namespace granary::dem {

namespace {

// 5-point Gauss-Legendre: exact for polynomials up to degree 9 (the integrands below are of
// degree 4 on each piece).
template <class F>
double gauss5(double a, double b, F&& f) {
    static constexpr std::array<double, 5> x{0.0, -0.5384693101056831, 0.5384693101056831, -0.9061798459386640,
                                             0.9061798459386640};
    static constexpr std::array<double, 5> w{0.5688888888888889, 0.4786286704993665, 0.4786286704993665,
                                             0.2369268850561891, 0.2369268850561891};
    const double half = 0.5 * (b - a), mid = 0.5 * (a + b);
    double s = 0.0;
    for (int k = 0; k < 5; ++k) s += w[k] * f(mid + half * x[k]);
    return half * s;
}

// The rotation by the vector phi as the Cayley quaternion (1, phi/2) / |.|.
Eigen::Quaterniond cayley(const Vec3& phi) {
    return Eigen::Quaterniond(1.0, 0.5 * phi.x(), 0.5 * phi.y(), 0.5 * phi.z()).normalized();
}

}  // namespace

ClumpShape ClumpShape::row(int spheres, double aspect_ratio) {
    if (spheres < 1) throw std::invalid_argument("clump: at least one sphere");
    if (!(aspect_ratio >= 1.0) || (spheres > 1 && aspect_ratio > spheres) || (spheres == 1 && aspect_ratio != 1.0))
        throw std::invalid_argument("clump: aspect ratio " + std::to_string(aspect_ratio) + " of a row of " +
                                    std::to_string(spheres) + " sphere(s) must lie in [1, " + std::to_string(spheres) +
                                    "] so that neighbours overlap or touch");
    ClumpShape s;
    s.aspect_ratio = aspect_ratio;
    if (spheres == 1 || aspect_ratio == 1.0) {
        s.member_x = {0.0};
        return s;  // one sphere: radius 1/2, I/m = 2/5 (1/2)^2
    }
    // Unit member radius first. Length / width = (2 + (n - 1) spacing) / 2.
    const int n = spheres;
    const double spacing = 2.0 * (aspect_ratio - 1.0) / (n - 1);
    std::vector<double> centre(n);
    for (int k = 0; k < n; ++k) centre[k] = (k - 0.5 * (n - 1)) * spacing;
    // Along x the union's cross-section is the disc of the nearest centre: rho^2 = 1 - (x - c_k)^2
    // between the midpoints to the neighbouring centres.
    double volume = 0.0, axial = 0.0, transverse = 0.0;
    for (int k = 0; k < n; ++k) {
        const double a = k == 0 ? centre[k] - 1.0 : 0.5 * (centre[k - 1] + centre[k]);
        const double b = k == n - 1 ? centre[k] + 1.0 : 0.5 * (centre[k] + centre[k + 1]);
        const double c = centre[k];
        auto rho2 = [c](double x) { return 1.0 - (x - c) * (x - c); };
        volume += gauss5(a, b, [&](double x) { return std::numbers::pi * rho2(x); });
        axial += gauss5(a, b, [&](double x) { return 0.5 * std::numbers::pi * rho2(x) * rho2(x); });
        transverse += gauss5(a, b, [&](double x) {
            return 0.25 * std::numbers::pi * rho2(x) * rho2(x) + std::numbers::pi * rho2(x) * x * x;
        });
    }
    // Rescale to the volume of a sphere of diameter 1.
    const double f = std::cbrt((std::numbers::pi / 6.0) / volume);
    s.member_radius = f;
    s.member_x.resize(n);
    for (int k = 0; k < n; ++k) s.member_x[k] = centre[k] * f;
    s.inertia_per_mass = Vec3(axial, transverse, transverse) * (f * f / volume);
    s.bounding_radius = (centre[n - 1] + 1.0) * f;
    return s;
}

int RigidClumps::add_shape(ClumpShape s) {
    shapes.push_back(std::move(s));
    return static_cast<int>(shapes.size()) - 1;
}

std::int32_t RigidClumps::add(ParticleStore& p, int shape_index, double scale_m, const Vec3& x, const Vec3& v,
                              const Eigen::Quaterniond& q, int type, double density_kg_m3) {
    const ClumpShape& s = shapes.at(shape_index);
    const double m = density_kg_m3 * (std::numbers::pi / 6.0) * scale_m * scale_m * scale_m;
    const std::int32_t c = static_cast<std::int32_t>(size());
    position.push_back(x);
    velocity.push_back(v);
    angular_momentum.push_back(Vec3::Zero());
    angular_velocity.push_back(Vec3::Zero());
    force.push_back(Vec3::Zero());
    torque.push_back(Vec3::Zero());
    orientation.push_back(q.normalized());
    axis.push_back(orientation.back() * Vec3::UnitX());
    inertia.push_back(m * scale_m * scale_m * s.inertia_per_mass);
    mass.push_back(m);
    scale.push_back(scale_m);
    shape.push_back(shape_index);
    for (int k = 0; k < s.size(); ++k)
        p.add_member(x + (s.member_x[k] * scale_m) * axis.back(), v, s.member_radius * scale_m, type, m / s.size(), c,
                     k);
    return c;
}

Vec3 RigidClumps::omega_from(std::size_t c, const Vec3& e) const {
    const double along = 1.0 / inertia[c].x(), across = 1.0 / inertia[c].y();
    const Vec3& l = angular_momentum[c];
    return across * l + ((along - across) * l.dot(e)) * e;
}

void RigidClumps::collect_forces(const ParticleStore& p) {
    std::fill(force.begin(), force.end(), Vec3::Zero());
    std::fill(torque.begin(), torque.end(), Vec3::Zero());
    for (std::size_t i = 0; i < p.size(); ++i) {
        const std::int32_t c = p.clump[i];
        if (c < 0) continue;
        force[c] += p.force[i];
        torque[c] += p.torque[i] + (p.position[i] - position[c]).cross(p.force[i]);
    }
}

void RigidClumps::kick(ParticleStore& p, double half_dt) {
    for (std::size_t c = 0; c < size(); ++c) {
        velocity[c] += (half_dt / mass[c]) * force[c];
        angular_momentum[c] += half_dt * torque[c];
        angular_velocity[c] = omega_from(c, axis[c]);
    }
    place_members(p, false);
}

void RigidClumps::kick_drift(ParticleStore& p, double dt) {
    const double h = 0.5 * dt;
    for (std::size_t c = 0; c < size(); ++c) {
        velocity[c] += (h / mass[c]) * force[c];
        angular_momentum[c] += h * torque[c];
        position[c] += dt * velocity[c];
        // The free symmetric top over dt (header): precession about L, spin about the axis.
        const double along = 1.0 / inertia[c].x(), across = 1.0 / inertia[c].y();
        const Vec3& l = angular_momentum[c];
        const Eigen::Quaterniond precession = cayley((dt * across) * l);
        const Eigen::Quaterniond spin = cayley(Vec3(dt * (along - across) * l.dot(axis[c]), 0.0, 0.0));
        orientation[c] = (precession * orientation[c] * spin).normalized();
        axis[c] = orientation[c] * Vec3::UnitX();
        angular_velocity[c] = omega_from(c, axis[c]);
    }
    place_members(p, true);
}

void RigidClumps::place_members(ParticleStore& p, bool positions) const {
    const std::int64_t n = static_cast<std::int64_t>(p.size());
#pragma omp parallel for schedule(static)
    for (std::int64_t i = 0; i < n; ++i) {
        const std::int32_t c = p.clump[i];
        if (c < 0) continue;
        const Vec3 arm = (shapes[shape[c]].member_x[p.member[i]] * scale[c]) * axis[c];
        if (positions) p.position[i] = position[c] + arm;
        p.velocity[i] = velocity[c] + angular_velocity[c].cross(arm);
        p.angular_velocity[i] = angular_velocity[c];
    }
}

void RigidClumps::remove_flagged(const std::vector<char>& flag, ParticleStore& p) {
    std::vector<std::int32_t> renumbered(size(), -1);
    std::int32_t next = 0;
    for (std::size_t c = 0; c < size(); ++c)
        if (!flag[c]) renumbered[c] = next++;
    for (std::int32_t& c : p.clump)
        if (c >= 0) {
            if (renumbered[c] < 0) throw std::logic_error("a member of a removed clump is still a particle");
            c = renumbered[c];
        }
    for_each_array([&](auto& a) { drop_flagged(a, flag); });
}

void RigidClumps::transfer(Archive& ar) {
    shapes.resize(ar.size(shapes.size(), 1000000, "clump shape count"));
    for (ClumpShape& s : shapes) {
        ar.transfer(s.member_x);
        ar.transfer(s.member_radius); ar.transfer(s.aspect_ratio); ar.transfer(s.inertia_per_mass); ar.transfer(s.bounding_radius);
    }
    for_each_array([&](auto& a) { ar.transfer(a); });
}

double RigidClumps::kinetic_energy() const {
    double e = 0.0;
    for (std::size_t c = 0; c < size(); ++c)
        e += 0.5 * mass[c] * velocity[c].squaredNorm() + 0.5 * angular_velocity[c].dot(angular_momentum[c]);
    return e;
}

Eigen::Quaterniond random_orientation(Rng& rng) {
    const double u1 = rng.uniform(), u2 = rng.uniform(), u3 = rng.uniform();
    const double a = std::sqrt(1.0 - u1), b = std::sqrt(u1);
    constexpr double two_pi = 2.0 * std::numbers::pi;
    return Eigen::Quaterniond(b * std::cos(two_pi * u3), a * std::sin(two_pi * u2), a * std::cos(two_pi * u2),
                              b * std::sin(two_pi * u3));
}

}  // namespace granary::dem
