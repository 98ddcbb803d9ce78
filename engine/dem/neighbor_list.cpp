#include "dem/neighbor_list.hpp"

#include "dem/huge_page_array.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

#include <omp.h>
#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace granary::dem {

#if defined(__GLIBC__)
namespace {
// The pair histories (several MB) are reallocated when the pair count outgrows them. glibc then
// raises its mmap threshold to their size (its dynamic threshold), so every later allocation
// below that size comes from the heap, which fragments and is not given back. A fixed threshold
// (which turns the dynamic one off) keeps blocks of 2 MB and more in their own mappings, returned
// when freed.
const bool kFixedMmapThreshold = mallopt(M_MMAP_THRESHOLD, 2 << 20) == 1;
// Below that, a rebuild's temporaries come and go from the heap. By default glibc gives the top
// of the heap back to the kernel when 128 KB of it are free, so the next rebuild faults the same
// pages in again (page by page, microseconds each). Kept up to 32 MB, the heap's freed blocks are
// reused. (The largest temporaries, the grid and the particles' reordered copies, are mapped
// apart and given back: huge_page_array.hpp.)
const bool kTrimThreshold = mallopt(M_TRIM_THRESHOLD, 32 << 20) == 1;
}  // namespace
#endif

void NeighborList::set_speed_skin(double time_s, double max_factor) {
    if (!(time_s >= 0.0 && std::isfinite(time_s))) throw std::invalid_argument("speed skin: time must be >= 0 s");
    if (!(max_factor >= 1.0 && std::isfinite(max_factor))) throw std::invalid_argument("speed skin: max factor must be >= 1");
    speed_skin_time_s_ = time_s;
    speed_skin_max_factor_ = max_factor;
}

bool NeighborList::needs_rebuild(const ParticleStore& p) const {
    if (position_at_build.size() != p.size()) return true;
    bool moved = false;
    for (std::size_t i = 0; i < p.size() && !moved; ++i) moved = moved_too_far(i, p.position[i]);
    return moved;
}

void NeighborList::transfer(Archive& ar, bool with_half_skins) {
    ar.transfer(builds_);
    ar.transfer(first); ar.transfer(partner); ar.transfer(history);
    ar.transfer(position_at_build); ar.transfer(ids_at_build);
    if (with_half_skins) {
        ar.transfer(half_skin);
        if (ar.loading() && half_skin.size() != position_at_build.size())
            throw std::runtime_error("checkpoint: corrupt neighbour list (half-skins)");
    } else if (ar.loading()) {
        half_skin.assign(position_at_build.size(), 0.5 * skin_);
    }
    if (ar.loading()) live.clear();
}

struct CellGrid {
    Vec3 origin;
    double cell = 0.0;
    std::int64_t nx = 1, ny = 1, nz = 1;
    // CSR over particles sorted by cell (up to 8 entries a particle): mapped for the build and
    // unmapped after it, so that it is not left as a free hole in the heap while the run steps.
    HugePageArray<std::int32_t> cell_start;

    // Clamped before the conversion: a particle outside the grid's box (see make_grid) goes to
    // an edge cell, however far out it is.
    std::int64_t coord(double v, double o, std::int64_t n) const {
        const double c = (v - o) / cell;
        return !(c > 0.0) ? 0 : c >= static_cast<double>(n - 1) ? n - 1 : static_cast<std::int64_t>(c);
    }
    std::int64_t index(const Vec3& x) const {
        return (coord(x.z(), origin.z(), nz) * ny + coord(x.y(), origin.y(), ny)) * nx +
               coord(x.x(), origin.x(), nx);
    }
};

namespace {

double cell_count(const Vec3& extent, double cell) {
    return (extent.x() / cell + 1) * (extent.y() / cell + 1) * (extent.z() / cell + 1);
}

// The box without the few particles farthest out along each axis (n / 128 + 1 a side).
void trimmed_box(const ParticleStore& p, Vec3& lo, Vec3& hi) {
    const std::size_t n = p.size(), k = std::min(n - 1, n / 128 + 1);
    std::vector<double> v(n);
    for (int d = 0; d < 3; ++d) {
        for (std::size_t i = 0; i < n; ++i) v[i] = p.position[i][d];
        std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
        lo[d] = v[k];
        std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(n - 1 - k), v.end());
        hi[d] = v[n - 1 - k];
    }
}

CellGrid make_grid(const ParticleStore& p, double skin) {
    CellGrid g;
    if (p.size() == 0) {  // e.g. walls set up before the first insertion: one empty cell
        g.origin = Vec3::Zero();
        g.cell = 1.0;
        return g;
    }
    Vec3 lo = Vec3::Constant(std::numeric_limits<double>::max());
    Vec3 hi = -lo;
    double r_min = std::numeric_limits<double>::max();
    for (std::size_t i = 0; i < p.size(); ++i) {
        lo = lo.cwiseMin(p.position[i]);
        hi = hi.cwiseMax(p.position[i]);
        r_min = std::min(r_min, p.radius[i]);
    }
    g.cell = 2.0 * r_min + skin;
    const double max_cells = 8.0 * static_cast<double>(p.size()) + 64.0;
    // A few stray grains far out (one flung from the bed, tunnelled through a wall) would make
    // the grid coarsen until the whole bed shares a few cells, and every build quadratic. When
    // the box without them is much smaller, the grid covers that box only: the strays are
    // clamped into its edge cells, and since clamping never moves two particles' cells further
    // apart, every pair within reach is still found. (A cloud that is sparse throughout, as
    // while filling, keeps its whole box.)
    if (cell_count((hi - lo).cwiseMax(Vec3::Constant(g.cell)), g.cell) > max_cells) {
        Vec3 tlo, thi;
        trimmed_box(p, tlo, thi);
        if (8.0 * cell_count((thi - tlo).cwiseMax(Vec3::Constant(g.cell)), g.cell) <
            cell_count((hi - lo).cwiseMax(Vec3::Constant(g.cell)), g.cell)) {
            lo = tlo;
            hi = thi;
        }
    }
    // Never more cells than a few per particle: a sparse cloud (e.g. while filling) gets
    // bigger cells rather than a huge empty grid.
    const Vec3 extent = (hi - lo).cwiseMax(Vec3::Constant(g.cell));
    while (cell_count(extent, g.cell) > max_cells) g.cell *= 1.25;
    g.origin = lo;
    g.nx = static_cast<std::int64_t>(extent.x() / g.cell) + 1;
    g.ny = static_cast<std::int64_t>(extent.y() / g.cell) + 1;
    g.nz = static_cast<std::int64_t>(extent.z() / g.cell) + 1;
    return g;
}

// The pair count changes a little at every build: grown to exactly its size, an array would
// be reallocated (and its fresh pages faulted in) whenever the count exceeds its last maximum.
// The headroom costs no resident memory: pages never touched are not backed.
template <class T>
void reserve_with_headroom(std::vector<T>& v, std::size_t n) {
    if (n > v.capacity()) v.reserve(n + n / 8);
}

// Pair owner rule: the larger r + h, ties broken by the lower id (stable under sorting). Written
// as r_i - r_j against h_j - h_i: with equal half-skins that is exactly "the larger particle"
// (a difference of doubles is 0 only when they are equal), whatever the rounding of r + h.
// (Bitwise operators: evaluated without branches, see build().)
inline bool owns(const ParticleStore& p, const double* half_skin, std::int32_t i, std::int32_t j) {
    const double dr = p.radius[i] - p.radius[j], dh = half_skin[j] - half_skin[i];
    return (dr > dh) | ((dr == dh) & (p.id[i] < p.id[j]));
}

}  // namespace

// The build's steps, in order: 1. sort the particles by cell; 2. their half-skins; 3. the live
// histories of the old list copied out; 4. the new pair lists; 5. the histories carried over.
std::vector<std::int32_t> NeighborList::build(ParticleStore& p) {
    ++builds_;
    CellGrid grid = make_grid(p, skin_);
    grid_cell_m_ = grid.cell;
    std::vector<std::int32_t> order = sort_by_cell(p, grid);
    set_half_skins(p);
    CarriedContacts carried;
    copy_out_live_histories(p, carried);
    find_pairs(p, grid);
    carry_over_histories(p, carried);
    position_at_build = p.position;
    ids_at_build = p.id;
    return order;
}

// Sorts p by cell (cache locality) and fills grid.cell_start. Returns the permutation.
std::vector<std::int32_t> NeighborList::sort_by_cell(ParticleStore& p, CellGrid& grid) {
    const std::size_t n = p.size();
    const std::int64_t cells = grid.nx * grid.ny * grid.nz;
    std::vector<std::int64_t>& cell_of = scratch_cell_of_;  // scratch buffers: kept between builds
    cell_of.resize(n);
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < n; ++i) cell_of[i] = grid.index(p.position[i]);
    grid.cell_start = HugePageArray<std::int32_t>(cells + 1);
    std::int32_t* const cell_start = grid.cell_start.get();
    std::fill(cell_start, cell_start + cells + 1, 0);
    for (std::size_t i = 0; i < n; ++i) ++grid.cell_start[cell_of[i] + 1];
    for (std::int64_t c = 0; c < cells; ++c) grid.cell_start[c + 1] += grid.cell_start[c];
    std::vector<std::int32_t> order(n);
    // Scattered through cell_start itself (no copy of the grid, up to 8 entries a particle): each
    // cell's start advances to the next one's, and is shifted back after.
    for (std::size_t i = 0; i < n; ++i) order[grid.cell_start[cell_of[i]]++] = static_cast<std::int32_t>(i);
    std::copy_backward(cell_start, cell_start + cells, cell_start + cells + 1);
    grid.cell_start[0] = 0;
    p.permute(order);
    return order;
}

// From the speeds, in the new order. (T = 0 or max factor 1: all skin/2.)
void NeighborList::set_half_skins(const ParticleStore& p) {
    const std::size_t n = p.size();
    const double base_half_skin = 0.5 * skin_, max_half_skin = speed_skin_max_factor_ * base_half_skin;
    half_skin.resize(n);
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < n; ++i)
        half_skin[i] = std::min(max_half_skin, std::max(base_half_skin, speed_skin_time_s_ * p.velocity[i].norm()));
}

// The live histories of the old list (still intact: it is indexed by the old order and
// ids_at_build), copied out compactly, bucketed by the owner's new index.
void NeighborList::copy_out_live_histories(const ParticleStore& p, CarriedContacts& carried) {
    const std::size_t n = p.size();
    const double* h = half_skin.data();
    std::int64_t max_id = p.next_id;
    std::vector<std::int32_t>& index_of_id = scratch_index_of_id_;
    index_of_id.assign(max_id, -1);
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < n; ++i) index_of_id[p.id[i]] = static_cast<std::int32_t>(i);
    const std::size_t old_n = first.empty() ? 0 : first.size() - 1;
    auto new_index_of_id = [&](std::int64_t id) -> std::int32_t { return id < max_id ? index_of_id[id] : -1; };
    auto new_index_of_old = [&](std::size_t i_old) { return new_index_of_id(ids_at_build[i_old]); };
    std::vector<std::int32_t>& bucket_start = scratch_bucket_start_;
    bucket_start.assign(n + 1, 0);
    sync_live();  // live[k] == 0 spares reading history[k] (most entries are not touching)
    auto has_history = [&](std::int32_t k) { return live[k] && !history[k].empty(); };
    // A live contact stays with its owner, unless its partner is gone or now owns the pair
    // (speed skins: the owners' r + h changed); the latter are carried over apart, below.
    auto new_partner = [&](std::int32_t k) { return new_index_of_id(ids_at_build[partner[k]]); };
    auto stays = [&](std::int32_t owner, std::int32_t j) { return j >= 0 && owns(p, h, owner, j); };
    // Old owners map one to one onto new ones, so each old owner writes only its own bucket.
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < old_n; ++i) {
        const std::int32_t owner = new_index_of_old(i);
        if (owner < 0) continue;
        std::int32_t live_count = 0;
        for (std::int32_t k = first[i]; k < first[i + 1]; ++k) live_count += has_history(k) && stays(owner, new_partner(k));
        bucket_start[owner + 1] += live_count;
    }
    for (std::size_t i = 0; i < n; ++i) bucket_start[i + 1] += bucket_start[i];
    auto copy_out = [&](std::int32_t k, std::int64_t partner_id, double sign, OldContact& c) {
        c.partner_id = partner_id;
        for (int d = 0; d < 3; ++d) {
            c.shear_displacement[d] = sign * history[k].shear_displacement[d];
            c.rolling_torque[d] = sign * history[k].rolling_torque[d];
        }
    };
    // (Default-initialised, not zeroed; released at the end: no resident memory between builds.)
    carried.old_contacts = HugePageArray<OldContact>(bucket_start.back());
    // Contacts that changed owner: seen from the new owner, the displacement and the rolling
    // torque change sign (the relative velocity and the rolling rate do).
    struct FlippedContact {
        std::int32_t new_owner;
        OldContact c;
    };
    std::vector<std::vector<FlippedContact>> flipped_by_thread;
#pragma omp parallel
    {
#pragma omp single
        flipped_by_thread.resize(omp_get_num_threads());
        std::vector<FlippedContact> flipped;  // private while it grows (false sharing)
#pragma omp for schedule(static)
        for (std::size_t i = 0; i < old_n; ++i) {
            const std::int32_t owner = new_index_of_old(i);
            if (owner < 0) continue;
            std::int32_t b = bucket_start[owner];
            for (std::int32_t k = first[i]; k < first[i + 1]; ++k) {
                if (!has_history(k)) continue;
                const std::int32_t j = new_partner(k);
                if (stays(owner, j)) {
                    copy_out(k, ids_at_build[partner[k]], 1.0, carried.old_contacts[b++]);
                } else if (j >= 0) {  // (j < 0: the partner is gone)
                    flipped.push_back({j, {}});
                    copy_out(k, ids_at_build[i], -1.0, flipped.back().c);
                }
            }
        }
        flipped_by_thread[omp_get_thread_num()] = std::move(flipped);
    }
    // Bucketed by new owner (few: the order within a bucket does not matter, each contact has
    // one entry to go to).
    std::size_t flipped_count = 0;
    for (const auto& f : flipped_by_thread) flipped_count += f.size();
    std::vector<std::int32_t>& flipped_start = scratch_flipped_start_;
    std::vector<OldContact>& flipped_contacts = carried.flipped;
    flipped_contacts.resize(flipped_count);
    if (flipped_count > 0) {
        flipped_start.assign(n + 1, 0);
        for (const auto& f : flipped_by_thread)
            for (const FlippedContact& c : f) ++flipped_start[c.new_owner + 1];
        for (std::size_t i = 0; i < n; ++i) flipped_start[i + 1] += flipped_start[i];
        std::vector<std::int32_t> fill(flipped_start.begin(), flipped_start.end() - 1);
        for (const auto& f : flipped_by_thread)
            for (const FlippedContact& c : f) flipped_contacts[fill[c.new_owner]++] = c.c;
    }
}

// Each thread scans a contiguous block of owners into its own buffer; the buffers,
// concatenated in thread order, are the CSR in owner order.
void NeighborList::find_pairs(const ParticleStore& p, const CellGrid& grid) {
    const std::size_t n = p.size();
    const double* h = half_skin.data();
    first.assign(n + 1, 0);
    std::vector<std::vector<std::int32_t>>& block_partners = scratch_block_partners_;
    const std::size_t expected_pairs = partner.size() + partner.size() / 8 + 64;
#pragma omp parallel
    {
#pragma omp single
        block_partners.resize(omp_get_num_threads());  // exactly: all of them are concatenated below
        // A private vector while it grows: the vectors of block_partners share a cache line, and
        // every resize writes its end pointer (false sharing).
        std::vector<std::int32_t> out = std::move(block_partners[omp_get_thread_num()]);
        out.clear();
        out.reserve(expected_pairs / omp_get_num_threads());
#pragma omp for schedule(static)
        for (std::size_t i = 0; i < n; ++i) {
            const Vec3& xi = p.position[i];
            const double ri = p.radius[i];
            const std::int32_t clump_i = p.clump[i];  // members of one clump never touch
            const double hi = h[i];
            // Partners have r_j + h_j <= r_i + h_i (owner rule), so pairs lie within 2 (r_i + h_i).
            const std::int64_t reach = static_cast<std::int64_t>(std::ceil((2.0 * ri + 2.0 * hi) / grid.cell));
            const std::int64_t cx = grid.coord(xi.x(), grid.origin.x(), grid.nx);
            const std::int64_t cy = grid.coord(xi.y(), grid.origin.y(), grid.ny);
            const std::int64_t cz = grid.coord(xi.z(), grid.origin.z(), grid.nz);
            const std::size_t before = out.size();
            std::size_t m = before;
            for (std::int64_t z = std::max<std::int64_t>(0, cz - reach); z <= std::min(grid.nz - 1, cz + reach); ++z)
                for (std::int64_t y = std::max<std::int64_t>(0, cy - reach); y <= std::min(grid.ny - 1, cy + reach); ++y) {
                    // Cells of one row are contiguous in the sorted particle order.
                    const std::int64_t row = (z * grid.ny + y) * grid.nx;
                    const std::int64_t x0 = std::max<std::int64_t>(0, cx - reach);
                    const std::int64_t x1 = std::min(grid.nx - 1, cx + reach);
                    const std::int32_t j0 = grid.cell_start[row + x0], j1 = grid.cell_start[row + x1 + 1];
                    out.resize(m + (j1 - j0));
                    std::int32_t* slot = out.data();
                    // Every candidate is written and kept or overwritten, without a branch: the
                    // tests go either way in no pattern (owner rule about half the time).
                    for (std::int32_t j = j0; j < j1; ++j) {
                        const bool other_body = (clump_i < 0) | (p.clump[j] != clump_i);
                        const double cut = ri + p.radius[j] + (hi + h[j]);
                        const bool near = (p.position[j] - xi).squaredNorm() < cut * cut;
                        slot[m] = j;
                        m += owns(p, h, static_cast<std::int32_t>(i), j) & other_body & near;
                    }
                }
            out.resize(m);
            first[i + 1] = static_cast<std::int32_t>(m - before);
        }
        block_partners[omp_get_thread_num()] = std::move(out);
    }
    for (std::size_t i = 0; i < n; ++i) first[i + 1] += first[i];
    partner.clear();
    reserve_with_headroom(partner, first.back());
    for (const auto& block : block_partners) partner.insert(partner.end(), block.begin(), block.end());
}

// The new histories: zero, but for the contacts carried over. The old history array is released
// before the new one is allocated (peak memory).
void NeighborList::carry_over_histories(const ParticleStore& p, CarriedContacts& carried) {
    const std::size_t n = p.size();
    const std::vector<std::int32_t>& bucket_start = scratch_bucket_start_;
    const std::vector<std::int32_t>& flipped_start = scratch_flipped_start_;
    if (static_cast<std::size_t>(first.back()) > history.capacity()) {
        std::vector<ContactHistory>().swap(history);  // released before the new one: peak memory
        reserve_with_headroom(history, first.back());
    }
    history.resize(first.back());  // reuses the old array when it is large enough; zeroed below
    reserve_with_headroom(live, first.back());
    live.resize(first.back());
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < n; ++i) {
        std::fill(history.begin() + first[i], history.begin() + first[i + 1], ContactHistory{});
        std::fill(live.begin() + first[i], live.begin() + first[i + 1], 0);
        // Carry over histories: few contacts per owner, so a linear search is cheapest.
        auto carry_over = [&](const OldContact& old) {
            for (std::int32_t k = first[i]; k < first[i + 1]; ++k)
                if (p.id[partner[k]] == old.partner_id) {
                    history[k].shear_displacement = Vec3(old.shear_displacement);
                    history[k].rolling_torque = Vec3(old.rolling_torque);
                    live[k] = 1;
                    break;
                }
        };
        for (std::int32_t b = bucket_start[i]; b < bucket_start[i + 1]; ++b) carry_over(carried.old_contacts[b]);
        if (!carried.flipped.empty())
            for (std::int32_t b = flipped_start[i]; b < flipped_start[i + 1]; ++b) carry_over(carried.flipped[b]);
    }
    carried.old_contacts.reset();
}

}  // namespace granary::dem
