#include "dem/insertion.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <unordered_map>

namespace granary::dem {

namespace {
double sphere_mass(double diameter, double density) {
    return density * std::numbers::pi / 6.0 * diameter * diameter * diameter;
}
}  // namespace

double InsertionSpecies::sample_diameter(Rng& rng) const {
    switch (distribution) {
        case DiameterDistribution::single: return diameter_m;
        case DiameterDistribution::uniform_diameter: return rng.uniform(diameter_min_m, diameter_max_m);
        case DiameterDistribution::uniform_volume: {
            const double a = diameter_min_m * diameter_min_m * diameter_min_m;
            const double b = diameter_max_m * diameter_max_m * diameter_max_m;
            return std::cbrt(rng.uniform(a, b));
        }
    }
    return diameter_m;
}

double InsertionSpecies::mean_particle_mass() const {
    const double k = density_kg_m3 * std::numbers::pi / 6.0;
    const double a = diameter_min_m, b = diameter_max_m;
    switch (distribution) {
        case DiameterDistribution::single: return sphere_mass(diameter_m, density_kg_m3);
        case DiameterDistribution::uniform_diameter:  // E[d^3] for d uniform in [a, b]
            return k * (b * b * b * b - a * a * a * a) / (4.0 * (b - a));
        case DiameterDistribution::uniform_volume: return k * 0.5 * (a * a * a + b * b * b);
    }
    return 0.0;
}

std::deque<PlannedParticle> plan_insertion(const std::vector<InsertionSpecies>& species, Rng& rng) {
    std::vector<PlannedParticle> all;
    for (std::size_t s = 0; s < species.size(); ++s) {
        const InsertionSpecies& sp = species[s];
        double mass = 0.0;
        while (mass < sp.target_mass_kg) {
            const double d = sp.sample_diameter(rng);
            const double m = sphere_mass(d, sp.density_kg_m3);
            // Keep the last particle only if it brings the total closer to the target.
            if (mass + m - sp.target_mass_kg > sp.target_mass_kg - mass) break;
            all.push_back({static_cast<int>(s), 0, 0.5 * d});
            mass += m;
        }
    }
    for (std::size_t k = all.size(); k > 1; --k) std::swap(all[k - 1], all[rng.below(k)]);  // Fisher-Yates
    return {all.begin(), all.end()};
}

std::vector<double> number_fractions(const std::vector<double>& mass_fractions,
                                     const std::vector<double>& particle_masses) {
    double sum = 0.0;
    for (std::size_t k = 0; k < mass_fractions.size(); ++k) sum += mass_fractions[k] / particle_masses[k];
    std::vector<double> w(mass_fractions.size());
    for (std::size_t k = 0; k < w.size(); ++k) w[k] = mass_fractions[k] / particle_masses[k] / sum;
    return w;
}

long long liggghts_particle_count(double target_mass, const std::vector<double>& w,
                                  const std::vector<double>& particle_masses) {
    double mean_mass = 0.0;
    for (std::size_t k = 0; k < w.size(); ++k) mean_mass += w[k] * particle_masses[k];
    return static_cast<long long>(std::floor(target_mass / mean_mass));
}

Vec3 CylinderRegion::sample_centre(Rng& rng, double r) const {
    const double reach = std::max(0.0, radius - r);
    double x, y;
    do {  // uniform in the disc by rejection
        x = rng.uniform(-reach, reach);
        y = rng.uniform(-reach, reach);
    } while (x * x + y * y > reach * reach);
    return Vec3(cx + x, cy + y, rng.uniform(z_min + r, std::max(z_min + r, z_max - r)));
}

namespace {
// Hash grid of the spheres near the region, for overlap tests during one event.
class OverlapGrid {
public:
    explicit OverlapGrid(double cell) : cell_(cell) {}
    void add(const Vec3& x, double r) {
        centres_.push_back(x);
        radii_.push_back(r);
        cells_[key(cell_of(x))].push_back(static_cast<int>(radii_.size() - 1));
    }
    bool overlaps(const Vec3& x, double r) const {
        const auto c = cell_of(x);
        for (int dz = -1; dz <= 1; ++dz)
            for (int dy = -1; dy <= 1; ++dy)
                for (int dx = -1; dx <= 1; ++dx) {
                    auto it = cells_.find(key({c[0] + dx, c[1] + dy, c[2] + dz}));
                    if (it == cells_.end()) continue;
                    for (int k : it->second) {
                        const double s = r + radii_[k];
                        if ((centres_[k] - x).squaredNorm() < s * s) return true;
                    }
                }
        return false;
    }

private:
    std::array<std::int64_t, 3> cell_of(const Vec3& x) const {
        return {static_cast<std::int64_t>(std::floor(x.x() / cell_)),
                static_cast<std::int64_t>(std::floor(x.y() / cell_)),
                static_cast<std::int64_t>(std::floor(x.z() / cell_))};
    }
    static std::int64_t key(const std::array<std::int64_t, 3>& c) {
        return ((c[2] & 0x1fffff) << 42) | ((c[1] & 0x1fffff) << 21) | (c[0] & 0x1fffff);
    }
    double cell_;
    std::vector<Vec3> centres_;
    std::vector<double> radii_;
    std::unordered_map<std::int64_t, std::vector<int>> cells_;
};
}  // namespace

InsertionEvent RegionInserter::insert(System& system, std::deque<PlannedParticle>& plan, int count,
                                      const std::vector<InsertionSpecies>& species) const {
    InsertionEvent ev;
    count = std::min<int>(count, static_cast<int>(plan.size()));
    if (count <= 0) return ev;
    std::vector<PlannedParticle> batch(plan.begin(), plan.begin() + count);
    plan.erase(plan.begin(), plan.begin() + count);
    // The radius a grain needs: its own, or its clump's bounding sphere.
    auto reach_of = [&](const PlannedParticle& pp) {
        const int shape = species[pp.species].clump_shape;
        return shape < 0 ? pp.radius_m : 2.0 * pp.radius_m * system.clumps.shapes.at(shape).bounding_radius;
    };
    std::stable_sort(batch.begin(), batch.end(),
                     [&](const PlannedParticle& a, const PlannedParticle& b) { return reach_of(a) > reach_of(b); });

    double r_max = reach_of(batch.front());
    const ParticleStore& p = system.particles;
    for (double r : p.radius) r_max = std::max(r_max, r);
    OverlapGrid grid(2.0 * r_max);
    for (std::size_t i = 0; i < p.size(); ++i) {
        const Vec3& x = p.position[i];
        const double dx = x.x() - region_.cx, dy = x.y() - region_.cy;
        const double reach = region_.radius + 2 * r_max;
        if (x.z() > region_.z_min - 2 * r_max && x.z() < region_.z_max + 2 * r_max && dx * dx + dy * dy < reach * reach)
            grid.add(x, p.radius[i]);
    }
    std::vector<PlannedParticle> failed;
    for (const PlannedParticle& pp : batch) {
        bool placed = false;
        const InsertionSpecies& sp = species[pp.species];
        const double reach = reach_of(pp);
        for (int t = 0; t < max_tries_ && !placed; ++t) {
            const Vec3 x = region_.sample_centre(system.rng(), reach);
            if (grid.overlaps(x, reach)) continue;
            if (sp.clump_shape < 0)
                system.add_particle(x, velocity_, pp.radius_m, sp.type);
            else
                system.add_clump(sp.clump_shape, 2.0 * pp.radius_m, x, velocity_, random_orientation(system.rng()),
                                 sp.type);
            grid.add(x, reach);
            placed = true;
        }
        if (placed) ++ev.placed;
        else failed.push_back(pp);
    }
    ev.deferred = static_cast<int>(failed.size());
    plan.insert(plan.begin(), failed.begin(), failed.end());
    return ev;
}

int particles_this_event(double rate_per_s, int every_steps, double dt, Rng& rng) {
    return static_cast<int>(std::floor(rate_per_s * every_steps * dt + rng.uniform()));
}

}  // namespace granary::dem
