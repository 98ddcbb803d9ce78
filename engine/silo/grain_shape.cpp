#include "silo/grain_shape.hpp"

namespace granary::silo {

std::optional<dem::ClumpShape> grain_clump(const SpeciesSpec& s) {
    if (s.aspect_ratio <= 1.0) return std::nullopt;
    return dem::ClumpShape::row(s.clump_spheres, s.aspect_ratio);
}

int spheres_per_grain(const SpeciesSpec& s) {
    const std::optional<dem::ClumpShape> clump = grain_clump(s);
    return clump ? clump->size() : 1;
}

double smallest_sphere_diameter(const SpeciesSpec& s) {
    const double grain = s.distribution == SizeDistribution::single ? s.diameter_m : s.diameter_min_m;
    const std::optional<dem::ClumpShape> clump = grain_clump(s);
    return clump ? grain * 2.0 * clump->member_radius : grain;
}

double largest_diameter(const SpeciesSpec& s) {
    return s.distribution == SizeDistribution::single ? s.diameter_m : s.diameter_max_m;
}

}  // namespace granary::silo
