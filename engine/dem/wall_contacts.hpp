#pragma once
// Particle-wall contacts: candidate primitives per particle (found at neighbour rebuilds)
// and history slots per particle, keyed by (wall, feature). Histories reset on separation.
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "dem/archive.hpp"
#include "dem/contact_law.hpp"
#include "dem/particles.hpp"
#include "dem/wall.hpp"

namespace granary::dem {

struct WallSlot {
    std::int32_t wall = -1;      // -1: free
    std::int32_t feature = -1;
    ContactHistory history;
};

class WallContactList {
public:
    // Rebuilds candidates for the (already sorted) particles, within r_i + 2 h_i of each (h_i:
    // its half-skin, NeighborList::half_skin); carries histories over by id.
    void build(const ParticleStore& p, const std::vector<std::unique_ptr<Wall>>& walls, std::span<const double> half_skin);

    // CSR over particles: candidates and slots of particle i are first[i] .. first[i+1]-1.
    std::vector<std::int32_t> first;
    std::vector<std::int32_t> candidate_wall, candidate_primitive;
    std::vector<WallSlot> slots;
    std::vector<std::int64_t> ids_at_build;

    void transfer(Archive& ar) {  // checkpoints
        ar.transfer(first); ar.transfer(candidate_wall); ar.transfer(candidate_primitive); ar.transfer(slots);
        ar.transfer(ids_at_build);
    }
};

}  // namespace granary::dem
