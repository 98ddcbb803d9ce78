#include "silo/outlet_counter.hpp"

#include <algorithm>

#include "dem/binary_io.hpp"

namespace granary::silo {

void OutletCounter::before_drift(dem::System& s) {
    const std::int64_t ids = s.particles.next_id;
    if (seen_above_.size() < static_cast<std::size_t>(ids)) {
        seen_above_.resize(ids, 0);
        counted_.resize(ids, 0);
    }
}

// Called for disjoint particle ranges at once: each grain writes only its own id's flags, and
// the rare crossings are queued under the lock. A flag is written only when it changes: ids are
// not in particle order, so the threads' grains share the flags' cache lines, and a store at
// every step by every grain above the outlet keeps those lines moving between the cores (at 2
// threads, 3.0x this function's 1-thread time against 1.1x when written on change).
void OutletCounter::see(std::int64_t i, std::int64_t id, double z) {
    if (z >= outlet_z_) {
        if (!seen_above_[id]) seen_above_[id] = 1;
    } else if (counting_ && seen_above_[id] && !counted_[id]) {
        counted_[id] = 1;
        const std::lock_guard<std::mutex> lock(crossings_mutex_);
        crossings_.push_back(i);
    }
}

void OutletCounter::after_drift_chunk(const dem::System& s, std::int64_t begin, std::int64_t end) {
    const dem::ParticleStore& p = s.particles;
    for (std::int64_t i = begin; i < end; ++i)
        if (!p.is_member(i)) see(i, p.id[i], p.position[i].z());
}

void OutletCounter::after_drift(dem::System& s) {
    const dem::ParticleStore& p = s.particles;
    // A clump is followed through its first member's id, at its centre of mass (placed after the
    // drift, so seen here).
    if (!s.clumps.empty())
        for (std::size_t i = 0; i < p.size(); ++i)
            if (p.is_member(i) && p.member[i] == 0) see(static_cast<std::int64_t>(i), p.id[i], s.clumps.position[p.clump[i]].z());
    // In particle order, whichever thread saw them: the events, and so the sums over them, do
    // not depend on the thread count.
    std::sort(crossings_.begin(), crossings_.end());
    for (const std::int64_t i : crossings_) {
        const bool clump = p.is_member(i);
        events_.push_back({s.time(), species_of_type_.at(p.type[i]), clump ? s.clumps.mass[p.clump[i]] : p.mass[i]});
    }
    crossings_.clear();
}

void OutletCounter::select_removals(const dem::System& s, std::vector<char>& flags) {
    const dem::ParticleStore& p = s.particles;
    for (std::size_t i = 0; i < p.size(); ++i)
        if (p.position[i].z() < removal_z_) flags[i] = 1;
}

double OutletCounter::discharged_mass(int species) const {
    double m = 0.0;
    for (const OutletEvent& e : events_)
        if (e.species == species) m += e.mass_kg;
    return m;
}

void OutletCounter::save(std::ostream& out) const {
    dem::BinaryWriter w(out);
    w.tag("OUTL");
    w.value(counting_);
    w.vector(seen_above_);
    w.vector(counted_);
    w.vector(events_);
}

void OutletCounter::load(std::istream& in) {
    dem::BinaryReader r(in);
    r.tag("OUTL");
    r.value(counting_);
    r.vector(seen_above_);
    r.vector(counted_);
    r.vector(events_);
}

}  // namespace granary::silo
