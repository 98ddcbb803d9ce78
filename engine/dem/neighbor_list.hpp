#pragma once
// Verlet neighbour list with a skin, built from a cell grid sized for the SMALLEST particles.
//
// Why this scheme: with cells sized for the coarse grains, at DR = 3 a cell holds dozens of
// fines and every fine would test them all. Instead cells are sized 2 r_min + skin, and each
// pair is owned by its larger particle (ties: the lower id). A particle therefore only looks
// for partners no larger than itself, within a stencil of ceil((2 r_i + skin)/h) cells: fines
// scan 27 cells, coarse grains (few) scan a wider block. The work per particle stays bounded,
// so a build is O(N) for any size ratio; the grid covers only the particles' bounding box.
//
// A build also sorts the particles by cell (cache locality) and carries contact histories
// over by particle id, so histories survive both rebuilds and reordering.
#include <cstdint>
#include <memory>
#include <vector>

#include "dem/contact_law.hpp"
#include "dem/particles.hpp"

namespace granary::dem {

class NeighborList {
public:
    explicit NeighborList(double skin_m = 0.0) : skin_(skin_m) {}

    double skin() const { return skin_; }
    void set_skin(double s) { skin_ = s; }

    // The rebuild criterion: particle i has moved more than half the skin since the build.
    bool moved_too_far(std::size_t i, const Vec3& x) const {
        return (x - position_at_build[i]).squaredNorm() > 0.25 * skin_ * skin_;
    }
    // True when the particle count changed or some particle moved too far.
    bool needs_rebuild(const ParticleStore& p) const;

    // Sorts p by cell and rebuilds the pair list. Returns the permutation applied
    // (new index k held old index order[k]).
    std::vector<std::int32_t> build(ParticleStore& p);

    // CSR: the pairs owned by particle i are entries first[i] .. first[i+1]-1.
    std::vector<std::int32_t> first;
    std::vector<std::int32_t> partner;
    std::vector<ContactHistory> history;
    // live[k] == 0: history[k] is known to be zero (the force loop skips resetting it). After a
    // build or a load, sync_live() sets it from the histories.
    std::vector<std::uint8_t> live;
    void sync_live() {
        if (live.size() == history.size()) return;
        live.resize(history.size());
        for (std::size_t k = 0; k < history.size(); ++k) live[k] = !history[k].empty();
    }
    std::vector<Vec3> position_at_build;
    std::vector<std::int64_t> ids_at_build;  // maps the list's indices to ids until the next build

    std::size_t pair_count() const { return partner.size(); }
    long long builds() const { return builds_; }
    void set_builds(long long b) { builds_ = b; }

private:
    double skin_;
    long long builds_ = 0;
    // A live history of the old list, copied out during build(). Trivially constructible: the
    // buffer, allocated per build and released after it, is not zeroed before being filled.
    struct OldContact {
        std::int64_t partner_id;
        double shear_displacement[3], rolling_torque[3];
    };
    // Scratch buffers of build(), kept so that a rebuild allocates nothing new (no heap growth
    // from buffers of changing sizes between rebuilds).
    std::vector<std::int64_t> scratch_cell_of_;
    std::vector<std::int32_t> scratch_index_of_id_, scratch_bucket_start_;
    std::vector<std::vector<std::int32_t>> scratch_block_partners_;
};

}  // namespace granary::dem
