#pragma once
// Snapshots for ParaView: VTK XML PolyData (.vtp) of particles and of wall triangles, and the
// .pvd collection that makes a series of them one time series. ASCII with 17 significant
// digits, so every number reads back exactly. Errors: std::runtime_error naming the file.
#include <span>
#include <string>
#include <vector>

#include "dem/mesh_wall.hpp"
#include "dem/particles.hpp"

namespace granary::dem {

// One point (with a vertex cell, so ParaView draws it) per particle at its centre, with point
// data id, type, radius, clump (-1 for a free sphere), velocity, angular_velocity, force (SI units).
void write_particles_vtp(const std::string& path, const ParticleStore& particles);

// One polygon per triangle, each with its own three points; cell data "face" = the index in
// `triangles` (the mesh wall's face number).
void write_triangles_vtp(const std::string& path, std::span<const Triangle> triangles);

struct PvdEntry {
    double time;       // [s]
    std::string file;  // as ParaView should open it: relative to the .pvd's folder
    int part = 0;      // several files at one time (particles, walls) differ by part
};
void write_pvd(const std::string& path, std::span<const PvdEntry> entries);

// A .pvd that grows with the run: each add rewrites it, so it stays valid if the run stops.
class PvdSeries {
public:
    explicit PvdSeries(std::string path) : path_(std::move(path)) {}
    void add(double time, std::string file, int part = 0);
    const std::vector<PvdEntry>& entries() const { return entries_; }

private:
    std::string path_;
    std::vector<PvdEntry> entries_;
};

}  // namespace granary::dem
