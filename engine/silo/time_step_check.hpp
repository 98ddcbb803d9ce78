#pragma once
// The time step against the fastest contact: the Rayleigh time of each species' smallest sphere
// (clump members included). Checked when a study file is read, naming the field, and again
// when a model is built, for cases that come from elsewhere than a study file.
#include <optional>
#include <string>

#include "silo/silo_case.hpp"

namespace granary::silo {

// Rayleigh time of the species' smallest sphere, s (dem::rayleigh_time).
double rayleigh_time_s(const SpeciesSpec& s);

// Why the case's time step cannot resolve its contacts: it is above the Rayleigh time of the
// smallest sphere of a species (the first such species is named). nullopt when it can.
std::optional<std::string> time_step_beyond_rayleigh(const SiloCase& c);

}  // namespace granary::silo
