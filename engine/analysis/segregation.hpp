#pragma once
// Trolley sampling of the discharge stream (thesis §3.2): the lab drives the silo over a paper
// strip at constant speed, so each strip sample is an equal slice of discharge time.
#include <cstddef>
#include <vector>

#include "analysis/curve.hpp"

namespace granary::analysis {

// One entry per particle leaving through the outlet, in time order.
struct DischargeEvents {
    std::vector<double> time_s;
    std::vector<bool> is_fines;
    std::vector<double> mass_kg;
};

struct TrolleySample {
    double t_start_s = 0.0, t_end_s = 0.0;   // the time slice
    double mass_kg = 0.0;
    double fines_fraction = 0.0;              // phi_F: fines mass / sample mass
    double fines_ratio = 0.0;                 // phi_F / phi_F0
    double cumulative_mass_ratio = 0.0;       // M / M0 at the end of the slice
};

// phi_F0 and M0 are taken from everything discharged (equal to the fill's when the silo
// empties). Slices run from the first to the last exit; empty slices are skipped.
// Throws DataError on empty or malformed events, or when no fines were discharged
// (phi_F / phi_F0 is undefined).
std::vector<TrolleySample> cut_trolley_samples(const DischargeEvents& events,
                                               std::size_t sample_count = 20);
// Same with a fixed slice length; the last slice may extend past the last exit.
std::vector<TrolleySample> cut_trolley_samples_every(const DischargeEvents& events, double slice_s);

// x = M/M0, y = phi_F/phi_F0, as the thesis plots it.
Curve fines_ratio_curve(const std::vector<TrolleySample>& samples);

}  // namespace granary::analysis
