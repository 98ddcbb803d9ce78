#pragma once
// What one silo run measures. Every number here is computed from the simulation.
#include <string>
#include <vector>

namespace granary::silo {

struct SpeciesMass {
    std::string name;
    double target_kg = 0.0;
    double achieved_kg = 0.0;
    long long count = 0;       // grains (a clump counts once)
};

struct TimeSample {            // every sample_interval_s of simulated time after the outlet opens
    double time_s = 0.0;       // since the stopper was removed
    std::vector<double> discharged_kg;   // per species, cumulative
    std::vector<double> inside_kg;       // per species
    long long particles_inside = 0;
};

struct SegregationSample {
    double mass_kg = 0.0;
    double fines_fraction = 0.0;         // phi_F of the sample
    double fines_ratio = 0.0;            // phi_F / phi_F0
    double cumulative_mass_ratio = 0.0;  // M / M0 at the end of the sample
};

struct FlowRateFit {
    double rate_kg_s = 0.0;
    double intercept_kg = 0.0;
    double r_squared = 0.0;
    double window_start_s = 0.0;
    double window_end_s = 0.0;
    bool valid = false;
};

struct SiloResult {
    std::string case_name;
    int replicate = 0;
    double scale = 1.0;
    std::vector<SpeciesMass> fill;        // as thesis Table 7.2
    long long particle_count = 0;
    double fill_time_s = 0.0, settle_time_s = 0.0, discharge_time_s = 0.0;
    bool jammed = false;
    double mass_left_kg = 0.0;
    double porosity = 0.0;                // settled bed, interior box
    double bulk_density_kg_m3 = 0.0;
    FlowRateFit flow;
    double beverloo_kg_s = 0.0;           // C = 0.58, k = 1.5, measured bulk density; NaN without porosity
    double arteaga_tuzun_limit = 0.0;     // 4 / (4 + DR); NaN for one species
    std::vector<TimeSample> series;
    std::vector<SegregationSample> segregation;
    long long steps = 0;
    double wall_seconds = 0.0;
    std::vector<std::string> warnings;
};

}  // namespace granary::silo
