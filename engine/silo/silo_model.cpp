#include "silo/silo_model.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "dem/mesh_wall.hpp"
#include "silo/grain_shape.hpp"
#include "silo/time_step_check.hpp"

namespace granary::silo {

SiloLayout SiloLayout::from(const SiloGeometry& g) {
    SiloLayout l;
    l.bin_radius_m = 0.5 * g.bin_diameter_m;
    l.bin_top_z_m = g.bin_height_m;
    l.outlet_radius_m = 0.5 * g.outlet_diameter_m;
    l.hopper_angle_rad = g.hopper_angle_deg * std::numbers::pi / 180.0;
    l.outlet_z_m = -(l.bin_radius_m - l.outlet_radius_m) / std::tan(l.hopper_angle_rad);
    return l;
}

double SiloLayout::wall_radius_at(double z) const {
    if (z >= 0.0) return bin_radius_m;
    return outlet_radius_m + (z - outlet_z_m) * std::tan(hopper_angle_rad);
}

dem::RollingModel to_dem(RollingModel m) {
    switch (m) {
        case RollingModel::none: return dem::RollingModel::none;
        case RollingModel::epsd2: return dem::RollingModel::epsd2;
        case RollingModel::cdt: return dem::RollingModel::cdt;
        case RollingModel::epsd: return dem::RollingModel::epsd;
    }
    return dem::RollingModel::epsd2;
}

dem::Material to_dem(const MaterialSpec& m) {
    return {m.youngs_modulus_pa, m.poisson_ratio, m.density_kg_m3};
}

namespace {

dem::PairCoefficients to_dem(const PairSpec& p) {
    return {p.restitution, p.sliding_friction, p.rolling_friction};
}
dem::DiameterDistribution to_dem(SizeDistribution d) {
    switch (d) {
        case SizeDistribution::single: return dem::DiameterDistribution::single;
        case SizeDistribution::uniform_diameter: return dem::DiameterDistribution::uniform_diameter;
        case SizeDistribution::uniform_volume: return dem::DiameterDistribution::uniform_volume;
    }
    return dem::DiameterDistribution::single;
}

void add_mesh_or(dem::System& sys, const std::optional<MeshRef>& mesh, int type, const std::string& label,
                 std::unique_ptr<dem::Wall> analytic) {
    if (mesh) {
        sys.add_wall(std::make_unique<dem::MeshWall>(type, label, mesh_triangles(*mesh, "geometry." + label + "_stl")));
    } else {
        sys.add_wall(std::move(analytic));
    }
}

}  // namespace

double metres_per_unit(MeshUnit unit) { return unit == MeshUnit::mm ? 1e-3 : 1.0; }

const std::vector<dem::Triangle>& mesh_triangles(const MeshRef& mesh, const std::string& field) {
    if (!mesh.triangles)
        throw std::invalid_argument(field + ": mesh " + mesh.sha256 + " was not resolved to its content");
    return *mesh.triangles;
}

SiloModel build_silo_model(const SiloCase& c) {
    if (c.species.empty() || c.species.size() > 2)
        throw std::invalid_argument("species: one (coarse) or two (coarse, fines) species expected");
    SiloModel m;
    m.layout = SiloLayout::from(c.geometry);
    m.min_diameter_m = 1e300;
    for (const SpeciesSpec& s : c.species) {
        m.min_diameter_m = std::min(m.min_diameter_m, smallest_sphere_diameter(s));
        m.max_diameter_m = std::max(m.max_diameter_m, largest_diameter(s));
    }

    dem::SystemSettings settings;
    settings.time_step_s = c.run.time_step_s;
    settings.skin_m = 0.4 * m.min_diameter_m;
    // Speed skins (dem::NeighborList): a grain gets a half-skin of its speed x 200 steps, up to
    // run.speed_skin_cap x skin/2. The grains falling below the outlet (about 1 m/s) otherwise
    // force a rebuild every 30-40 steps while the bed creeps. A larger cap means fewer rebuilds
    // and more listed pairs: in steady flow of the `perf` bench case the default cap of 4 rebuilds
    // about half as often as 2, for 7-8 % more particle-steps/s and 3 % more memory. Numerics
    // only: the lists stay complete, and results differ by round-off (the order of the force sums).
    settings.skin_speed_time_s = 200.0 * c.run.time_step_s;
    settings.skin_max_factor = c.run.speed_skin_cap;
    settings.rolling = to_dem(c.contact.rolling_model);
    settings.rolling_parameters.epsd_viscous_damping = c.contact.epsd_viscous_damping;
    settings.threads = c.run.threads;
    settings.force_lanes = c.run.force_lanes;
    m.system = std::make_unique<dem::System>(settings);
    dem::System& sys = *m.system;

    // Materials: one type per species, then the two wall zones.
    for (const SpeciesSpec& s : c.species) m.species_type.push_back(sys.materials.add_type(s.name, to_dem(s.material)));
    const int bin = sys.materials.add_type("bin", to_dem(c.contact.wall_material));
    const int hopper = sys.materials.add_type("hopper", to_dem(c.contact.wall_material));
    const int coarse = m.species_type[0];
    sys.materials.set_pair(coarse, coarse, to_dem(c.contact.coarse_coarse));
    sys.materials.set_pair(coarse, bin, to_dem(c.contact.coarse_bin));
    sys.materials.set_pair(coarse, hopper, to_dem(c.contact.coarse_hopper));
    if (c.species.size() == 2) {
        const int fines = m.species_type[1];
        sys.materials.set_pair(coarse, fines, to_dem(c.contact.coarse_fines));
        sys.materials.set_pair(fines, fines, to_dem(c.contact.fines_fines));
        sys.materials.set_pair(fines, bin, to_dem(c.contact.fines_bin));
        sys.materials.set_pair(fines, hopper, to_dem(c.contact.fines_hopper));
    }

    // The fastest contact is the smallest particle's: refuse a step that does not resolve it.
    if (const auto why = time_step_beyond_rayleigh(c)) throw std::invalid_argument("run.time_step_s: " + *why);
    double min_rayleigh = 1e300;
    for (const SpeciesSpec& s : c.species) min_rayleigh = std::min(min_rayleigh, rayleigh_time_s(s));
    if (c.run.time_step_s > c.run.max_time_step_fraction_of_rayleigh * min_rayleigh)
        m.warnings.push_back("time step is " + std::to_string(100.0 * c.run.time_step_s / min_rayleigh) +
                             " % of the smallest Rayleigh time");

    const SiloLayout& l = m.layout;
    add_mesh_or(sys, c.geometry.bin_stl, bin, "bin",
                std::make_unique<dem::CylinderWall>(bin, "bin", 0.0, 0.0, l.bin_radius_m, 0.0, l.bin_top_z_m));
    add_mesh_or(sys, c.geometry.hopper_stl, hopper, "hopper",
                std::make_unique<dem::ConeWall>(hopper, "hopper", 0.0, 0.0, 0.0, l.bin_radius_m, l.outlet_z_m,
                                                l.outlet_radius_m));
    m.stopper_wall = sys.add_wall(std::make_unique<dem::PlaneWall>(bin, "stopper", dem::Vec3(0, 0, l.outlet_z_m),
                                                                   dem::Vec3(0, 0, 1), true));

    for (std::size_t k = 0; k < c.species.size(); ++k) {
        const SpeciesSpec& s = c.species[k];
        dem::InsertionSpecies is;
        is.type = m.species_type[k];
        is.density_kg_m3 = s.material.density_kg_m3;
        is.diameter_m = s.diameter_m;
        is.distribution = to_dem(s.distribution);
        is.diameter_min_m = s.diameter_min_m;
        is.diameter_max_m = s.diameter_max_m;
        is.target_mass_kg = c.fill_mass_kg * s.mass_fraction;
        if (const std::optional<dem::ClumpShape> clump = grain_clump(s)) is.clump_shape = sys.add_clump_shape(*clump);
        m.species.push_back(is);
    }
    return m;
}

}  // namespace granary::silo
