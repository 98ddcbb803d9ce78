#pragma once
// Rigid clumps of overlapping spheres (multisphere grains: dimers, trimers).
//
// The member spheres are ordinary particles of ParticleStore, so the contact kernel, the
// neighbour list and the walls see spheres and need no change; a clump moves its members as
// one rigid body. Per step (System::step):
//   collect: member forces -> F and the torque T about the clump's centre of mass
//   kick:    V += dt/2 F / M,  L += dt/2 T              (angular momentum L, world frame)
//   drift:   X += dt V;  the orientation quaternion q turned as a free symmetric top (below)
//   place:   x_m = X + s_m e,  v_m = V + w x (x_m - X),  w_m = w,  e = q e_x
// The shapes are rows of spheres along the body x axis, so a clump is a symmetric top:
// w = L / I_t + (1/I_a - 1/I_t) (L.e) e exactly (I_a about the axis, I_t across it). Between
// kicks L and L.e are constant and the free motion is exact in closed form: a precession about L
// at |L| / I_t (world frame, left factor) and a spin about e_x at (1/I_a - 1/I_t) L.e (body frame,
// right factor): q <- p(dt L / I_t) q s(dt (1/I_a - 1/I_t) L.e e_x), each factor the Cayley
// quaternion (1, phi/2)/|.| of its rotation vector phi (exactly a rotation; its angle
// 2 atan(|phi|/2) is |phi| to third order). So a torque-free clump keeps e.L and its energy.
// Members carry inv_mass = inv_inertia = 0, so the sphere integrator leaves them alone. A
// member's mass is its share of the clump's (equal shares: with the symmetric rows built here
// gravity then exerts no torque about the centre of mass). Outlet counting, fill masses and the
// contact damping see that share. (LIGGGHTS damps with the whole clump's mass; for a dimer hit
// across its axis the mass the contact point really carries, 1/(1/M + d^2/I), is about 0.6 M,
// closer to the share M/2 than to M.)
//
// Pairs of members of one clump are never neighbours (NeighborList skips them).
#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "dem/archive.hpp"
#include "dem/particles.hpp"
#include "dem/rng.hpp"
#include "dem/vec3.hpp"

namespace granary::dem {

// A row of equal spheres along the body x axis, sized for a volume-equivalent diameter of 1
// (the clump has the volume of a sphere of diameter 1). Scale lengths by the grain's
// volume-equivalent diameter d, masses by rho d^3, moments by rho d^5.
struct ClumpShape {
    std::vector<double> member_x;  // centres along x, symmetric about 0 [per unit d]
    double member_radius = 0.5;    // [per unit d]
    double aspect_ratio = 1.0;     // length / width
    Vec3 inertia_per_mass = Vec3::Constant(0.1);  // principal moments / mass [per unit d^2]
    double bounding_radius = 0.5;  // of the whole clump about its centre [per unit d]

    // `spheres` in a row (>= 1) with length / width = aspect_ratio, 1 <= aspect_ratio <= spheres
    // (neighbours overlap or touch); one sphere when aspect_ratio == 1.
    // Volume and moments of the union are integrated exactly (piecewise polynomial along x).
    static ClumpShape row(int spheres, double aspect_ratio);
    int size() const { return static_cast<int>(member_x.size()); }
};

// Clump state as contiguous arrays, like ParticleStore.
class RigidClumps {
public:
    std::vector<Vec3> position, velocity, angular_momentum, angular_velocity, force, torque;
    std::vector<Eigen::Quaterniond> orientation;  // q: body -> world
    std::vector<Vec3> axis;                       // e = q e_x, the row's direction (kept with q)
    std::vector<Vec3> inertia;                    // principal moments (I_a, I_t, I_t) [kg m^2]
    std::vector<double> mass, scale;              // [kg], volume-equivalent diameter [m]
    std::vector<std::int32_t> shape;              // index into shapes
    std::vector<ClumpShape> shapes;

    std::size_t size() const { return position.size(); }
    bool empty() const { return position.empty(); }
    int add_shape(ClumpShape s);

    // Adds a clump of shapes[shape_index] with volume-equivalent diameter `scale_m` and its
    // members to `p` (ids taken from p), oriented by q. Returns the clump index.
    std::int32_t add(ParticleStore& p, int shape_index, double scale_m, const Vec3& x, const Vec3& v,
                     const Eigen::Quaterniond& q, int type, double density_kg_m3);

    // F and T of every clump from its members' forces and torques (serial, in particle order:
    // deterministic for any thread count).
    void collect_forces(const ParticleStore& p);
    // Half kick of V and L with the collected F and T, then the members' velocities and spins.
    void kick(ParticleStore& p, double half_dt);
    // Half kick, drift and rotation, then the members' positions, velocities and spins.
    void kick_drift(ParticleStore& p, double dt);

    // Removes the flagged clumps and renumbers the clump index of the remaining members (the
    // members themselves are removed by the caller).
    void remove_flagged(const std::vector<char>& flag, ParticleStore& p);

    double kinetic_energy() const;  // translational + rotational [J]

    void transfer(Archive& ar);  // checkpoints: the shapes, then every array

private:
    template <class F>
    void for_each_array(F&& f) {
        f(position); f(velocity); f(angular_momentum); f(angular_velocity); f(force); f(torque);
        f(orientation); f(axis); f(inertia); f(mass); f(scale); f(shape);
    }
    Vec3 omega_from(std::size_t c, const Vec3& axis) const;   // of clump c were its axis `axis`
    void place_members(ParticleStore& p, bool positions) const;
};

// A rotation drawn uniformly over SO(3) (Shoemake's method).
Eigen::Quaterniond random_orientation(Rng& rng);

}  // namespace granary::dem
