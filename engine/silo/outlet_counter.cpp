#include "silo/outlet_counter.hpp"

#include "dem/binary_io.hpp"

namespace granary::silo {

void OutletCounter::after_drift(dem::System& s) {
    const dem::ParticleStore& p = s.particles;
    if (seen_above_.size() < static_cast<std::size_t>(p.next_id)) {
        seen_above_.resize(p.next_id, 0);
        counted_.resize(p.next_id, 0);
    }
    for (std::size_t i = 0; i < p.size(); ++i) {
        // A clump is followed through its first member's id, at its centre of mass.
        if (p.is_member(i) && p.member[i] != 0) continue;
        const bool clump = p.is_member(i);
        const double z = clump ? s.clumps.position[p.clump[i]].z() : p.position[i].z();
        const std::int64_t id = p.id[i];
        if (z >= outlet_z_) {
            seen_above_[id] = 1;
        } else if (counting_ && seen_above_[id] && !counted_[id]) {
            counted_[id] = 1;
            events_.push_back({s.time(), species_of_type_.at(p.type[i]), clump ? s.clumps.mass[p.clump[i]] : p.mass[i]});
        }
    }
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
