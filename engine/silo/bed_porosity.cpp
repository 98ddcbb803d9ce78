#include "silo/bed_porosity.hpp"

#include <algorithm>
#include <cmath>
#include <unordered_map>
#include <vector>

#include "dem/rng.hpp"

namespace granary::silo {

namespace {
// The free surface's lowest point: the minimum over radial rings of the highest centre.
double lowest_surface_height(const dem::ParticleStore& p, const SiloLayout& l, double margin) {
    constexpr int rings = 8;
    std::vector<double> top(rings, -1e300);
    const double r_max = l.bin_radius_m - margin;
    for (std::size_t i = 0; i < p.size(); ++i) {
        const double rho = std::hypot(p.position[i].x(), p.position[i].y());
        if (rho >= r_max) continue;
        const int ring = std::min(rings - 1, static_cast<int>(rho / r_max * rings));
        top[ring] = std::max(top[ring], p.position[i].z());
    }
    return *std::min_element(top.begin(), top.end());
}
}  // namespace

PorosityMeasurement measure_bed_porosity(const dem::ParticleStore& p, const SiloLayout& l,
                                         double margin, long long points, std::uint64_t seed) {
    PorosityMeasurement m;
    if (p.size() == 0) return m;
    m.z_low_m = l.outlet_z_m + margin;
    m.z_high_m = lowest_surface_height(p, l, margin) - margin;
    if (m.z_high_m <= m.z_low_m) return m;

    double r_max = 0.0;
    for (double r : p.radius) r_max = std::max(r_max, r);
    const double cell = 2.0 * r_max;
    auto key = [&](double x, double y, double z) {
        const auto c = [&](double v) { return static_cast<std::int64_t>(std::floor(v / cell)) & 0x1fffff; };
        return (c(z) << 42) | (c(y) << 21) | c(x);
    };
    std::unordered_map<std::int64_t, std::vector<int>> grid;
    for (std::size_t i = 0; i < p.size(); ++i)
        grid[key(p.position[i].x(), p.position[i].y(), p.position[i].z())].push_back(static_cast<int>(i));

    const double cos_angle = std::cos(l.hopper_angle_rad);
    dem::Rng rng(seed);
    long long inside_solid = 0, sampled = 0;
    while (sampled < points) {
        const double z = rng.uniform(m.z_low_m, m.z_high_m);
        // Keep `margin` from the wall, measured normal to it (the cone's normal is tilted).
        const double reach = l.wall_radius_at(z) - (z < 0.0 ? margin / cos_angle : margin);
        if (reach <= 0.0) continue;
        const double x = rng.uniform(-reach, reach), y = rng.uniform(-reach, reach);
        if (x * x + y * y > reach * reach) continue;
        ++sampled;
        bool solid = false;
        for (int dz = -1; dz <= 1 && !solid; ++dz)
            for (int dy = -1; dy <= 1 && !solid; ++dy)
                for (int dx = -1; dx <= 1 && !solid; ++dx) {
                    auto it = grid.find(key(x + dx * cell, y + dy * cell, z + dz * cell));
                    if (it == grid.end()) continue;
                    for (int i : it->second) {
                        const double r = p.radius[i];
                        if ((p.position[i] - dem::Vec3(x, y, z)).squaredNorm() < r * r) {
                            solid = true;
                            break;
                        }
                    }
                }
        inside_solid += solid;
    }
    const double solid_fraction = static_cast<double>(inside_solid) / static_cast<double>(sampled);
    m.porosity = 1.0 - solid_fraction;
    m.standard_error = std::sqrt(solid_fraction * (1 - solid_fraction) / static_cast<double>(sampled));
    m.points = sampled;
    m.valid = true;
    return m;
}

}  // namespace granary::silo
