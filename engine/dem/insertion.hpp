#pragma once
// Insertion: what to insert (a plan that reaches each species' target mass to within one
// particle) and where (random positions in a region, rejecting overlaps).
//
// LIGGGHTS turns mass fractions into number fractions and counts particles, so a crowded
// region that drops small particles overshoots with coarse ones. Here the plan fixes every
// particle up front and a particle that cannot be placed waits for the next event instead.
#include <cstdint>
#include <deque>
#include <vector>

#include "dem/rng.hpp"
#include "dem/system.hpp"

namespace granary::dem {

enum class DiameterDistribution {
    single,            // every particle the nominal diameter
    uniform_diameter,  // diameter uniform in [min, max] (by number)
    uniform_volume,    // particle volume uniform in [min^3, max^3] (by number)
};

struct InsertionSpecies {
    int type = 0;
    double density_kg_m3 = 0.0;
    double diameter_m = 0.0;
    DiameterDistribution distribution = DiameterDistribution::single;
    double diameter_min_m = 0.0, diameter_max_m = 0.0;
    double target_mass_kg = 0.0;
    // -1: spheres. Otherwise an index into System::clumps.shapes: each grain is a clump with the
    // sampled diameter as its volume-equivalent diameter, in a random orientation.
    int clump_shape = -1;

    double sample_diameter(Rng& rng) const;
    double mean_particle_mass() const;  // of the distribution
};

// Checkpoints carry this struct's bytes: its padding is a field, so every byte is defined and
// the same run writes the same checkpoint.
struct PlannedParticle {
    int species;
    std::int32_t padding = 0;
    double radius_m;  // of the sphere, or of the clump's volume-equivalent sphere
};

// Draws particles per species until each target mass is met to within one particle (the
// last particle is kept if that lands closer to the target), then shuffles the whole list.
std::deque<PlannedParticle> plan_insertion(const std::vector<InsertionSpecies>& species, Rng& rng);

// LIGGGHTS particledistribution/discrete: number fractions from mass fractions.
std::vector<double> number_fractions(const std::vector<double>& mass_fractions,
                                     const std::vector<double>& particle_masses);
long long liggghts_particle_count(double target_mass, const std::vector<double>& number_fractions,
                                  const std::vector<double>& particle_masses);

// Vertical cylinder region.
struct CylinderRegion {
    double cx = 0.0, cy = 0.0, radius = 0.0, z_min = 0.0, z_max = 0.0;
    Vec3 sample_centre(Rng& rng, double particle_radius) const;  // sphere fully inside
};

struct InsertionEvent {
    int placed = 0;
    int deferred = 0;  // could not be placed: back to the front of the plan
};

class RegionInserter {
public:
    RegionInserter(CylinderRegion region, Vec3 velocity, int max_tries = 50)
        : region_(region), velocity_(velocity), max_tries_(max_tries) {}

    // Takes up to `count` particles from the plan, largest first, and places each at a random
    // non-overlapping position (tested against particles, not walls). A clump is placed by
    // its bounding sphere, which must clear the existing particles and the region's side.
    InsertionEvent insert(System& system, std::deque<PlannedParticle>& plan, int count,
                          const std::vector<InsertionSpecies>& species) const;

    const CylinderRegion& region() const { return region_; }

private:
    CylinderRegion region_;
    Vec3 velocity_;
    int max_tries_;
};

// Particles per event at `rate` per second every `every` steps: floor(rate every dt + U).
int particles_this_event(double rate_per_s, int every_steps, double dt, Rng& rng);

}  // namespace granary::dem
