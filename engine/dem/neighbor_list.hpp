#pragma once
// Verlet neighbour list with a skin, built from a cell grid sized for the SMALLEST particles.
//
// Why this scheme: with cells sized for the coarse grains, at DR = 3 a cell holds dozens of
// fines and every fine would test them all. Instead cells are sized 2 r_min + skin, and each
// pair is owned by its larger particle (ties: the lower id). A particle therefore only looks
// for partners no larger than itself, within a stencil of ceil((2 r_i + skin)/h) cells: fines
// scan 27 cells, coarse grains (few) scan a wider block. The work per particle stays bounded,
// so a build is O(N) for any size ratio; the grid covers only the particles' bounding box (or,
// when a few grains far out would make that box much larger, the box without them: those are
// clamped into its edge cells).
//
// A build also sorts the particles by cell (cache locality) and carries contact histories
// over by particle id, so histories survive both rebuilds and reordering.
//
// Speed-adapted skins (set_speed_skin): each particle gets its own half-skin h_i, from its speed
// at the build (h_i = v_i T, at least skin/2, at most max_factor skin/2), pairs are listed within
// r_i + r_j + h_i + h_j and a rebuild is due when some particle has moved more than its own h_i.
// Why: the particles that trigger the rebuilds are few and fast (in a silo, those falling below
// the outlet, 30-40 steps per half-skin at dt 1e-5 s), while the bed creeps. The owner rule
// becomes "the larger r + h" (ties: the lower id), so that a particle's stencil covers all its
// partners; a pair can then change owner between builds, and its history is carried over to the
// new owner, seen from its side (negated). With max_factor 1 (or T = 0) every h_i is skin/2 and
// the list, the owners and the results are those of a single skin, bit for bit.
#include <cstdint>
#include <memory>
#include <vector>

#include "dem/archive.hpp"
#include "dem/contact_law.hpp"
#include "dem/huge_page_array.hpp"
#include "dem/particles.hpp"

namespace granary::dem {

struct CellGrid;  // the build's cell grid (neighbor_list.cpp)

class NeighborList {
public:
    explicit NeighborList(double skin_m = 0.0) : skin_(skin_m) {}

    double skin() const { return skin_; }
    void set_skin(double s) { skin_ = s; }
    // time_s: T above (0: one skin for all); max_factor >= 1.
    void set_speed_skin(double time_s, double max_factor);

    // The rebuild criterion: particle i has moved more than its half-skin since the build.
    bool moved_too_far(std::size_t i, const Vec3& x) const {
        return (x - position_at_build[i]).squaredNorm() > half_skin[i] * half_skin[i];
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
    std::vector<double> half_skin;           // h_i [m] of the build, in its order
    std::vector<std::int64_t> ids_at_build;  // maps the list's indices to ids until the next build

    std::size_t pair_count() const { return partner.size(); }
    long long builds() const { return builds_; }
    // The cell edge of the last build's grid [m]: 2 r_min + skin, larger only for a cloud sparse
    // throughout (a few grains far out do not coarsen it).
    double grid_cell_m() const { return grid_cell_m_; }

    // Checkpoints: the list as built (live[] is not saved: recomputed by sync_live()). Without
    // half-skins (an older checkpoint), they are set to skin/2 on loading, as it was built.
    void transfer(Archive& ar, bool with_half_skins);

private:
    double skin_;
    double speed_skin_time_s_ = 0.0, speed_skin_max_factor_ = 1.0;
    long long builds_ = 0;
    double grid_cell_m_ = 0.0;
    // A live history of the old list, copied out during build(). Trivially constructible: the
    // buffer, allocated per build and released after it, is not zeroed before being filled.
    struct OldContact {
        std::int64_t partner_id;
        double shear_displacement[3], rolling_torque[3];
    };
    // The live histories of the old list, bucketed by their new owner: those that stay with
    // their owner (scratch_bucket_start_), and those that changed owner (scratch_flipped_start_).
    struct CarriedContacts {
        HugePageArray<OldContact> old_contacts;
        std::vector<OldContact> flipped;
    };
    // The steps of build().
    std::vector<std::int32_t> sort_by_cell(ParticleStore& p, CellGrid& grid);
    void set_half_skins(const ParticleStore& p);
    void copy_out_live_histories(const ParticleStore& p, CarriedContacts& carried);
    void find_pairs(const ParticleStore& p, const CellGrid& grid);
    void carry_over_histories(const ParticleStore& p, CarriedContacts& carried);
    // Scratch buffers of build(), kept so that a rebuild allocates nothing new (no heap growth
    // from buffers of changing sizes between rebuilds).
    std::vector<std::int64_t> scratch_cell_of_;
    std::vector<std::int32_t> scratch_index_of_id_, scratch_bucket_start_, scratch_flipped_start_;
    std::vector<std::vector<std::int32_t>> scratch_block_partners_;
};

}  // namespace granary::dem
