#pragma once
// The thesis rig as a DEM system: materials, walls (bin, hopper, stopper) and species.
#include <memory>
#include <string>
#include <vector>

#include "dem/insertion.hpp"
#include "dem/mesh_wall.hpp"
#include "dem/system.hpp"
#include "silo/silo_case.hpp"

namespace granary::silo {

struct SiloLayout {
    double bin_radius_m, bin_top_z_m;
    double outlet_radius_m, outlet_z_m;   // outlet plane z < 0; the hopper meets the bin at z = 0
    double hopper_angle_rad;

    static SiloLayout from(const SiloGeometry& g);
    // Radius of the silo wall at height z (cone below 0, cylinder above).
    double wall_radius_at(double z) const;
};

struct SiloModel {
    SiloLayout layout;
    std::unique_ptr<dem::System> system;
    std::vector<dem::InsertionSpecies> species;   // [0] coarse, [1] fines
    std::vector<int> species_type;                // material type of each species
    int stopper_wall = -1;
    double min_diameter_m = 0.0;   // of the smallest sphere (clump members included): sets the skin
    double max_diameter_m = 0.0;   // of the largest grain (volume-equivalent for clumps)
    std::vector<std::string> warnings;
};

// Builds materials, walls and species for a case. Deterministic: a checkpoint can be loaded
// into a freshly built model. Throws std::invalid_argument for a time step the contacts
// cannot resolve.
SiloModel build_silo_model(const SiloCase& c);

dem::RollingModel to_dem(RollingModel m);
dem::Material to_dem(const MaterialSpec& m);

// The triangles attached to a mesh reference; std::invalid_argument naming `field` and the hash
// when nobody resolved it (a run never falls back to reading a file).
const std::vector<dem::Triangle>& mesh_triangles(const MeshRef& mesh, const std::string& field);

}  // namespace granary::silo
