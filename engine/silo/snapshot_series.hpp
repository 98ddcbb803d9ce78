#pragma once
// Optional ParaView output of a silo run (run.vtk_interval_s > 0 and a snapshot directory):
//   DIR/walls.vtp          the bin and hopper surface (the case's STL meshes, else a 96-facet mesh)
//   DIR/particles_NNNNN.vtp one file per snapshot (id, type, radius, velocity, angular velocity, force)
//   DIR/run.pvd            the time series of both (simulated time [s]); open this one
// The snapshot times are part of the run's checkpoint, so a resumed run continues the same series.
#include <string>
#include <vector>

#include "dem/particles.hpp"
#include "dem/vtk_writer.hpp"
#include "silo/silo_case.hpp"

namespace granary::silo {

class SnapshotSeries {
public:
    // Writes walls.vtp; `times_so_far` (from a checkpoint) re-creates the entries already written.
    SnapshotSeries(std::string dir, const SiloCase& c, const std::vector<double>& times_so_far);

    // Writes snapshot number times().size() of `particles` at simulated time `time_s`.
    void write(double time_s, const dem::ParticleStore& particles);
    const std::vector<double>& times() const { return times_; }

private:
    static std::string particle_file(std::size_t index);
    void add_entries(double time_s, std::size_t index);

    std::string dir_;
    dem::PvdSeries pvd_;
    std::vector<double> times_;
};

}  // namespace granary::silo
