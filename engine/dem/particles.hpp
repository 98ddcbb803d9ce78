#pragma once
// Particle state as contiguous arrays (structure of arrays): the force and integration loops
// stream through them. Index = position in the arrays (changes when sorted); id = identity.
#include <cstdint>
#include <vector>

#include "dem/archive.hpp"
#include "dem/vec3.hpp"

namespace granary::dem {

struct ParticleStore {
    std::vector<Vec3> position, velocity, angular_velocity, force, torque;
    std::vector<double> radius, mass, inv_mass, inv_inertia;  // sphere: I = 0.4 m R^2
    std::vector<int> type;
    std::vector<std::int64_t> id;
    // Rigid clumps (rigid_clumps.hpp): the clump a member sphere belongs to (-1: a free sphere)
    // and its place in the clump's shape. Members have inv_mass = inv_inertia = 0.
    std::vector<std::int32_t> clump, member;
    std::int64_t next_id = 0;

    std::size_t size() const { return position.size(); }

    std::int64_t add(const Vec3& x, const Vec3& v, double radius_m, int type_index,
                     double density_kg_m3);
    // A member sphere of clump `clump_index`, with its share of the clump's mass.
    std::int64_t add_member(const Vec3& x, const Vec3& v, double radius_m, int type_index, double mass_kg,
                            std::int32_t clump_index, std::int32_t member_index);
    bool is_member(std::size_t i) const { return clump[i] >= 0; }

    // Reorders every array: new index k holds the particle that was at order[k].
    void permute(const std::vector<std::int32_t>& order);
    // Removes the particles whose flag is set, keeping the others in order.
    void remove_flagged(const std::vector<char>& flag);

    void transfer(Archive& ar);  // checkpoints: next_id, then every array

    double kinetic_energy() const;  // translational + rotational of the free spheres [J]
    double total_mass() const;
};

}  // namespace granary::dem
