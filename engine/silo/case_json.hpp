#pragma once
// A case as the job payload in the queue: a lossless round trip of every field.
#include <nlohmann/json.hpp>

#include "silo/silo_case.hpp"

namespace granary::silo {

nlohmann::json case_to_json(const SiloCase& c);
// Checks structure and types (a payload is a case the engine wrote, not user input); throws
// StudyError naming the field.
SiloCase case_from_json(const nlohmann::json& j);

}  // namespace granary::silo
