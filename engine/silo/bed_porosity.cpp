#include "silo/bed_porosity.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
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
// The spheres sorted into cubic cells of one largest diameter (counting sort: two arrays, no
// allocation per cell), so that a point is tested against the spheres of its 27 cells only.
class SphereCells {
public:
    explicit SphereCells(const dem::ParticleStore& p) {
        double r_max = 0.0;
        dem::Vec3 lo = p.position[0], hi = p.position[0];
        for (std::size_t i = 0; i < p.size(); ++i) {
            r_max = std::max(r_max, p.radius[i]);
            lo = lo.cwiseMin(p.position[i]);
            hi = hi.cwiseMax(p.position[i]);
        }
        // Cells of at least one diameter, coarser where a stray grain spreads the box: at most
        // 8 cells a sphere, so the grid's size is bounded by the particle count.
        cell_ = 2.0 * r_max;
        origin_ = lo;
        const double max_cells = 8.0 * static_cast<double>(p.size()) + 64.0;
        const dem::Vec3 extent = hi - lo;
        while ((extent.x() / cell_ + 1) * (extent.y() / cell_ + 1) * (extent.z() / cell_ + 1) > max_cells) cell_ *= 1.25;
        for (int d = 0; d < 3; ++d) n_[d] = static_cast<std::int64_t>(extent[d] / cell_) + 1;
        start_.assign(static_cast<std::size_t>(n_[0] * n_[1] * n_[2]) + 1, 0);
        std::vector<std::int64_t> cell_of(p.size());
        for (std::size_t i = 0; i < p.size(); ++i) {
            const auto c = coords(p.position[i]);
            cell_of[i] = index(c[0], c[1], c[2]);
            ++start_[static_cast<std::size_t>(cell_of[i]) + 1];
        }
        for (std::size_t c = 1; c < start_.size(); ++c) start_[c] += start_[c - 1];
        member_.resize(p.size());
        std::vector<std::int32_t> fill(start_.begin(), start_.end() - 1);
        for (std::size_t i = 0; i < p.size(); ++i) member_[fill[cell_of[i]]++] = static_cast<std::int32_t>(i);
    }

    // Whether x lies inside some sphere.
    bool covers(const dem::ParticleStore& p, const dem::Vec3& x) const {
        const auto c = coords(x);
        for (std::int64_t cz = std::max<std::int64_t>(0, c[2] - 1); cz <= std::min(n_[2] - 1, c[2] + 1); ++cz)
            for (std::int64_t cy = std::max<std::int64_t>(0, c[1] - 1); cy <= std::min(n_[1] - 1, c[1] + 1); ++cy)
                for (std::int64_t cx = std::max<std::int64_t>(0, c[0] - 1); cx <= std::min(n_[0] - 1, c[0] + 1); ++cx) {
                    const std::int64_t k = index(cx, cy, cz);
                    for (std::int32_t m = start_[k]; m < start_[k + 1]; ++m) {
                        const std::int32_t i = member_[m];
                        if ((p.position[i] - x).squaredNorm() < p.radius[i] * p.radius[i]) return true;
                    }
                }
        return false;
    }

private:
    // A point's cell; outside the spheres' box by more than a cell, a coordinate beyond the grid
    // (whose neighbours then hold no sphere that can reach it).
    std::array<std::int64_t, 3> coords(const dem::Vec3& x) const {
        std::array<std::int64_t, 3> c;
        for (int d = 0; d < 3; ++d)
            c[d] = std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor((x[d] - origin_[d]) / cell_)), -2, n_[d] + 1);
        return c;
    }
    std::int64_t index(std::int64_t x, std::int64_t y, std::int64_t z) const { return (z * n_[1] + y) * n_[0] + x; }

    double cell_ = 0.0;
    dem::Vec3 origin_;
    std::array<std::int64_t, 3> n_{};
    std::vector<std::int32_t> start_, member_;  // CSR: the spheres of cell k are member_[start_[k] .. start_[k+1])
};
}  // namespace

PorosityMeasurement measure_bed_porosity(const dem::ParticleStore& p, const SiloLayout& l,
                                         double margin, long long points, std::uint64_t seed) {
    PorosityMeasurement m;
    if (p.size() == 0) return m;
    m.z_low_m = l.outlet_z_m + margin;
    m.z_high_m = lowest_surface_height(p, l, margin) - margin;
    if (m.z_high_m <= m.z_low_m) return m;

    const SphereCells cells(p);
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
        const bool solid = cells.covers(p, dem::Vec3(x, y, z));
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
