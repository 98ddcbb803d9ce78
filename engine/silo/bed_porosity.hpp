#pragma once
// Porosity of a settled bed inside an interior region away from walls and free surface
// (thesis Table 6.2 measured it with Voronoi cells in an interior box). Here: Monte Carlo
// point sampling of the solid fraction, with its own random stream so that measuring does
// not change the simulation.
#include <cstdint>

#include "dem/particles.hpp"
#include "silo/silo_model.hpp"

namespace granary::silo {

struct PorosityMeasurement {
    double porosity = 0.0;
    double standard_error = 0.0;
    double z_low_m = 0.0, z_high_m = 0.0;   // the sampled slab
    long long points = 0;
    bool valid = false;                     // false: the bed is too shallow for an interior region
    char padding[7] = {};                   // checkpoints carry these bytes: every one is defined
};

PorosityMeasurement measure_bed_porosity(const dem::ParticleStore& p, const SiloLayout& layout,
                                         double wall_margin_m, long long points = 200000,
                                         std::uint64_t seed = 12345);

}  // namespace granary::silo
