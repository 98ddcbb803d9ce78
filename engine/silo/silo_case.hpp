#pragma once
// One fully specified silo run: what a study file expands into (study.hpp) and what
// run_silo_case (silo_run.hpp) consumes. SI units throughout. Defaults: the thesis rig
// (shared/docs/thesis-digest.md) with the Test 15 coefficients.
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace granary::dem {
struct Triangle;
}

namespace granary::silo {

enum class MeshUnit { m, mm };   // the unit of an STL file's coordinates

// A wall mesh, named by its content: the SHA-256 of the STL file's bytes, so a case (and the
// study's digest) pins the geometry, and no run ever names a file of the host it runs on.
struct MeshRef {
    std::string sha256;                 // 64 lowercase hex digits
    MeshUnit unit = MeshUnit::m;
    // The triangles in metres, attached by whoever resolved the content (the worker after
    // checking the hash; a local tool that read the file). Not part of any payload: a run of a
    // mesh without them is refused.
    std::shared_ptr<const std::vector<dem::Triangle>> triangles;

    // The same content in the same unit (the triangles follow from them).
    friend bool operator==(const MeshRef& a, const MeshRef& b) { return a.sha256 == b.sha256 && a.unit == b.unit; }
};

double metres_per_unit(MeshUnit unit);
bool is_sha256_hex(const std::string& s);   // 64 lowercase hex digits

struct SiloGeometry {
    double bin_diameter_m = 0.150;
    double bin_height_m = 0.2165;           // cylinder walls from z = 0 to this height
    double hopper_angle_deg = 35.0;         // half-angle of the cone to the vertical
    double outlet_diameter_m = 0.029;       // outlet at z = -(R_bin - R_out)/tan(angle)
    std::optional<MeshRef> bin_stl;         // optional meshes replacing the analytic walls
    std::optional<MeshRef> hopper_stl;
};

struct MaterialSpec {
    double youngs_modulus_pa = 2.5e7;
    double poisson_ratio = 0.25;
    double density_kg_m3 = 1348.0;
};

// Coefficients of one contact pair.
struct PairSpec {
    double restitution = 0.5;
    double sliding_friction = 0.4;
    double rolling_friction = 0.3;
};

enum class RollingModel { none, epsd2, cdt, epsd };

struct ContactSpec {
    RollingModel rolling_model = RollingModel::epsd2;
    double epsd_viscous_damping = 0.0;      // eta_r, used by the epsd model only
    PairSpec coarse_coarse{0.5, 0.4, 0.3};
    PairSpec coarse_fines{0.5, 0.4, 0.7};
    PairSpec fines_fines{0.5, 0.4, 0.7};
    PairSpec coarse_bin{0.5, 0.4, 0.6};     // coarse - cylindrical bin wall
    PairSpec fines_bin{0.5, 0.4, 0.9};
    PairSpec coarse_hopper{0.5, 0.4, 0.6};  // coarse - hopper wall (sandpaper in the lab)
    PairSpec fines_hopper{0.5, 0.4, 0.9};
    MaterialSpec wall_material{};
};

// A species: one diameter, or a sieve cut sampled between min and max.
enum class SizeDistribution { single, uniform_diameter, uniform_volume };

struct SpeciesSpec {
    std::string name;
    double diameter_m = 0.00368;            // nominal (single size, or mean of the cut)
    SizeDistribution distribution = SizeDistribution::single;
    double diameter_min_m = 0.0;            // sieve cut bounds when distribution != single
    double diameter_max_m = 0.0;
    double mass_fraction = 1.0;             // of the fill
    MaterialSpec material{};
    // Grain shape: 1 = spheres; above 1, each grain is a rigid row of clump_spheres overlapping
    // spheres with this length / width (at most clump_spheres), of the same volume as the sphere
    // of its diameter (diameters are volume-equivalent).
    double aspect_ratio = 1.0;
    int clump_spheres = 2;
};

enum class FillingProtocol { stream, batches };

struct FillingSpec {
    FillingProtocol protocol = FillingProtocol::stream;
    // Insertion cylinder on the axis (thesis §5.2).
    double region_radius_m = 0.05;
    double region_z_min_m = 0.05;
    double region_z_max_m = 0.30;
    double insertion_rate_per_s = 500000.0; // particles per second
    int insert_every_steps = 200;
    double initial_velocity_z_m_s = -1.0;
    // Lab-like batches: n equal-mass batches, each poured through the region and settled.
    int batch_count = 10;
};

struct RunControl {
    double time_step_s = 1e-5;
    double max_time_step_fraction_of_rayleigh = 0.5; // warn above, refuse above 1
    double settle_kinetic_energy_per_particle_j = 1e-9; // settle criterion (mean KE per particle)
    double max_fill_time_s = 6.0;
    double max_settle_time_s = 3.0;
    double max_discharge_time_s = 30.0;
    double jam_time_s = 1.0;                // nothing out for this long: jammed
    double sample_interval_s = 1e-3;        // mass-vs-time records
    int segregation_samples = 20;           // trolley samples
    double segregation_slice_s = 0.0;       // if > 0, use slices of this length instead
    double flow_fit_low = 0.2;              // steady window: fraction of the discharged mass
    double flow_fit_high = 0.8;
    double vtk_interval_s = 0.0;            // 0: no snapshots
    int threads = 2;
    int force_lanes = 2;                    // results are bit-identical for threads <= lanes
    double speed_skin_cap = 4.0;            // neighbour half-skins up to this x skin/2 (silo_model.cpp)
    std::uint64_t seed = 1;
};

struct SiloCase {
    std::string name;                       // e.g. "A" or "dr2.16_f0.30"
    double diameter_ratio = 0.0;            // 0 for one species
    double fines_fraction = 0.0;            // fines mass fraction of the fill
    int replicate = 0;
    double scale = 1.0;                     // fill mass multiplier (documented in schema/)
    bool scale_geometry = false;            // also shrink bin and hopper (not the outlet)
    double fill_mass_kg = 2.274;            // target mass after scaling
    SiloGeometry geometry{};
    ContactSpec contact{};
    std::vector<SpeciesSpec> species;       // species[0] = coarse, species[1] = fines (if any)
    FillingSpec filling{};
    RunControl run{};
};

}  // namespace granary::silo
