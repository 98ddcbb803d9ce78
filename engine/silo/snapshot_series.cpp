#include "silo/snapshot_series.hpp"

#include <cstdio>
#include <filesystem>

#include "dem/mesh_wall.hpp"
#include "silo/silo_model.hpp"

namespace granary::silo {

namespace {

constexpr const char* kWallsFile = "walls.vtp";
constexpr int kFacetsAround = 96;   // as the analytic walls' stand-in in bench/liggghts

std::vector<dem::Triangle> silo_surface(const SiloCase& c) {
    const SiloLayout l = SiloLayout::from(c.geometry);
    const dem::SiloMesh mesh = dem::make_silo_mesh(l.bin_radius_m, 0.0, l.bin_top_z_m, l.outlet_radius_m, l.outlet_z_m,
                                                   kFacetsAround);
    std::vector<dem::Triangle> bin =
        c.geometry.bin_stl ? mesh_triangles(*c.geometry.bin_stl, "geometry.bin_stl") : mesh.bin;
    const std::vector<dem::Triangle>& hopper =
        c.geometry.hopper_stl ? mesh_triangles(*c.geometry.hopper_stl, "geometry.hopper_stl") : mesh.hopper;
    bin.insert(bin.end(), hopper.begin(), hopper.end());
    return bin;
}

}  // namespace

SnapshotSeries::SnapshotSeries(std::string dir, const SiloCase& c, const std::vector<double>& times_so_far)
    : dir_(std::move(dir)), pvd_((std::filesystem::path(dir_) / "run.pvd").string()) {
    std::filesystem::create_directories(dir_);
    dem::write_triangles_vtp((std::filesystem::path(dir_) / kWallsFile).string(), silo_surface(c));
    for (double t : times_so_far) {
        add_entries(t, times_.size());
        times_.push_back(t);
    }
}

std::string SnapshotSeries::particle_file(std::size_t index) {
    char name[32];
    std::snprintf(name, sizeof name, "particles_%05zu.vtp", index);
    return name;
}

void SnapshotSeries::add_entries(double time_s, std::size_t index) {
    pvd_.add(time_s, particle_file(index), 0);
    pvd_.add(time_s, kWallsFile, 1);
}

void SnapshotSeries::write(double time_s, const dem::ParticleStore& particles) {
    const std::size_t index = times_.size();
    dem::write_particles_vtp((std::filesystem::path(dir_) / particle_file(index)).string(), particles);
    add_entries(time_s, index);
    times_.push_back(time_s);
}

}  // namespace granary::silo
