#pragma once
// Counts each grain once, the first time its centre (of mass, for a clump) is seen below the
// outlet plane after having been seen above it (LIGGGHTS fix massflow/mesh ... count once), and
// removes particles that have fallen well clear of the silo (a clump goes whole: System).
#include <cstdint>
#include <mutex>
#include <vector>

#include "dem/system.hpp"

namespace granary::silo {

// Checkpoints carry this struct's bytes: its padding is a field, so every byte is defined.
struct OutletEvent {
    double time_s;      // system time of the crossing
    int species;
    std::int32_t padding = 0;
    double mass_kg;     // of the grain (a sphere, or a whole clump)
};

class OutletCounter : public dem::StepHook {
public:
    OutletCounter(double outlet_z_m, double removal_z_m, std::vector<int> species_of_type)
        : outlet_z_(outlet_z_m), removal_z_(removal_z_m), species_of_type_(std::move(species_of_type)) {}

    void set_counting(bool on) { counting_ = on; }
    void before_drift(dem::System& s) override;
    void after_drift_chunk(const dem::System& s, std::int64_t begin, std::int64_t end) override;
    void after_drift(dem::System& s) override;
    void select_removals(const dem::System& s, std::vector<char>& flags) override;

    const std::vector<OutletEvent>& events() const { return events_; }
    double discharged_mass(int species) const;

    void transfer(dem::Archive& ar);  // checkpoints

private:
    double outlet_z_, removal_z_;
    std::vector<int> species_of_type_;
    bool counting_ = false;
    void see(std::int64_t i, std::int64_t id, double z);  // grain i (id), its centre at height z

    std::vector<char> seen_above_, counted_;  // by particle id
    std::vector<std::int64_t> crossings_;     // this step's, by particle index (see after_drift)
    std::mutex crossings_mutex_;
    std::vector<OutletEvent> events_;
};

}  // namespace granary::silo
