#pragma once
// JSON forms of what workers and the server exchange over HTTP (/api/worker/...). The
// readers are strict: they validate every field and reject unknown ones.
#include <nlohmann/json.hpp>

#include "jobs/job_source.hpp"
#include "common/json_fields.hpp"
#include "store/queue.hpp"
#include "silo/silo_run.hpp"

namespace granary::server::wire {

nlohmann::json to_json(const WorkerIdentity& who);
WorkerIdentity identity_from(FieldReader& body);

nlohmann::json to_json(const Claim& claim);
Claim claim_from_json(const nlohmann::json& j);
// {"claim": <claim> or null, "unfinished": n}
nlohmann::json to_json(const ClaimOutcome& outcome);
ClaimOutcome claim_outcome_from_json(const nlohmann::json& j);

nlohmann::json to_json(const ProgressReport& progress);
ProgressReport progress_from_json(const nlohmann::json& j, const std::string& path);

ProgressReport progress_report(const silo::RunProgress& progress, bool resumed_from_checkpoint);

}  // namespace granary::server::wire
