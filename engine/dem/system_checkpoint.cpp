// The checkpoint: the whole dynamic state, each owner transferring its own part.
#include <istream>
#include <ostream>
#include <stdexcept>
#include <string>

#include "dem/system.hpp"

namespace granary::dem {

// Bumped whenever the layout changes, so that a checkpoint of another build is refused by name
// instead of misread (2: rigid clumps; 3: per-particle half-skins, after the list). Format 2 is
// still read: its lists were built with one skin.
constexpr std::uint32_t kCheckpointFormat = 3;
constexpr std::uint32_t kOldestCheckpointFormat = 2;

void System::transfer(Archive& ar) {
    ar.tag("GSYS");
    std::uint32_t format = kCheckpointFormat;
    ar.transfer(format);
    if (ar.loading() && (format < kOldestCheckpointFormat || format > kCheckpointFormat))
        throw std::runtime_error("checkpoint: format " + std::to_string(format) + " was written by another build; this one reads formats " +
                                 std::to_string(kOldestCheckpointFormat) + " to " + std::to_string(kCheckpointFormat) +
                                 " (run the case again from the start)");
    ar.transfer(step_);
    ar.transfer(time_s_);
    ar.transfer(rebuild_pending_);
    ar.transfer(forces_current_);
    rng_.transfer(ar);
    ar.tag("PART");
    particles.transfer(ar);
    ar.tag("CLMP");
    clumps.transfer(ar);
    ar.tag("NEIG");
    neighbors_.transfer(ar, /*with_half_skins=*/format >= 3);
    ar.tag("WALL");
    std::vector<char> active;
    for (const auto& wall : walls_) active.push_back(wall->active());
    ar.transfer(active);
    if (ar.loading()) {
        if (active.size() != walls_.size()) throw std::runtime_error("checkpoint: wall count differs from the set-up");
        for (std::size_t i = 0; i < walls_.size(); ++i) walls_[i]->set_active(active[i]);
    }
    wall_contacts_.transfer(ar);
    ar.transfer(lane_begin_);
    if (ar.loading()) {
        kinematics_fresh_ = false;  // the packed copy (not saved) is of the state before the load
        find_lane_reach();
        refresh_pair_table();
    }
}

void System::save(std::ostream& out) const {
    Archive ar(out);
    const_cast<System&>(*this).transfer(ar);  // a writing archive only reads what it is given
}

void System::load(std::istream& in) {
    Archive ar(in);
    transfer(ar);
}

}  // namespace granary::dem
