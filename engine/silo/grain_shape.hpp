#pragma once
// A species' grain shape (SpeciesSpec::aspect_ratio, clump_spheres) as the engine builds it.
#include <optional>

#include "dem/rigid_clumps.hpp"
#include "silo/silo_case.hpp"

namespace granary::silo {

// The clump of the species' grains (per unit volume-equivalent diameter); nullopt for spheres.
std::optional<dem::ClumpShape> grain_clump(const SpeciesSpec& s);
// Spheres per grain: 1, or the clump's members.
int spheres_per_grain(const SpeciesSpec& s);
// Diameter of the smallest sphere in the simulation for this species: the smallest grain's,
// or the smallest grain's member spheres' (this sets the Rayleigh time step).
double smallest_sphere_diameter(const SpeciesSpec& s);
// Volume-equivalent diameter of the species' largest grain: its size, or its sieve cut's top.
double largest_diameter(const SpeciesSpec& s);

}  // namespace granary::silo
