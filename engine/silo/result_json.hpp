#pragma once
// A result as JSON (the worker's report, the stored record): a lossless round trip, NaN and inf
// included.
#include <nlohmann/json.hpp>

#include "silo/silo_result.hpp"

namespace granary::silo {

nlohmann::json result_to_json(const SiloResult& r);
// Every field must be present; throws StudyError naming the first one missing or malformed.
SiloResult result_from_json(const nlohmann::json& j);

}  // namespace granary::silo
