#include "silo/time_step_check.hpp"

#include "analysis/field_table.hpp"
#include "dem/material.hpp"
#include "silo/grain_shape.hpp"
#include "silo/silo_model.hpp"

namespace granary::silo {

double rayleigh_time_s(const SpeciesSpec& s) {
    return dem::rayleigh_time(0.5 * smallest_sphere_diameter(s), to_dem(s.material));
}

std::optional<std::string> time_step_beyond_rayleigh(const SiloCase& c) {
    using analysis::format_number;
    for (const SpeciesSpec& s : c.species) {
        const double t_r = rayleigh_time_s(s);
        if (c.run.time_step_s > t_r)
            return "time step " + format_number(c.run.time_step_s) + " s exceeds the Rayleigh time " +
                   format_number(t_r) + " s of the smallest " + s.name + " sphere (d = " +
                   format_number(smallest_sphere_diameter(s) * 1e3) + " mm" +
                   (s.aspect_ratio > 1 ? ", a clump member" : "") + ")";
    }
    return std::nullopt;
}

}  // namespace granary::silo
