#pragma once
// Studies and jobs as the user sees them: submission (idempotent), listings, status with
// progress and ETA, job details with provenance, and a job's time series. Knows the study
// format only through silo::parse_study_text.
#include <cstdint>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "catalog/mesh_catalog.hpp"
#include "silo/silo_result.hpp"
#include "silo/study.hpp"
#include "store/store.hpp"

namespace granary::server {

struct Submission {
    std::string text;                              // the study file
    std::string source_name;                       // its file name, for provenance ('' if none)
    std::optional<std::string> idempotency_key;    // same key again: the same study, created once
};

struct SubmitPolicy {
    std::size_t max_study_bytes = 1 << 20;         // the study without its inline meshes
    int max_failures = 3;                          // stored per job (QueueConfig::max_failures)
    MeshLimits meshes;                             // each inline mesh
    // A case estimated above this many particle-steps is refused (silo::estimated_cost); 0: no limit.
    double max_particle_steps = silo::kDefaultMaxParticleSteps;
};

class StudyCatalog {
public:
    explicit StudyCatalog(Store& store) : store_(store) {}

    // {"created": bool, "study": <summary>, "jobs": [...]}. Throws ServiceError for bad input
    // (nothing is written then) or an idempotency key reused for a different file. Inline
    // meshes are stored with the study and replaced by their references in the stored text;
    // a reference to a mesh the catalog lacks is refused by its field.
    nlohmann::json submit(const Submission& submission, const SubmitPolicy& policy);

    nlohmann::json list();                         // {"studies": [<summary>...]}
    nlohmann::json study(std::int64_t study_id);   // <summary> + "jobs"
    nlohmann::json job(std::int64_t job_id);       // state, attempts, progress, error, provenance, result
    std::string timeseries_csv(std::int64_t job_id);
    // A done job's result; not_found, or conflict naming the job's state when it has none.
    silo::SiloResult done_result(std::int64_t job_id);
    // The study file as parsed (its cases expanded); not_found when there is no such study.
    silo::Study parsed_study(std::int64_t study_id);

private:
    nlohmann::json summary(std::int64_t study_id);
    nlohmann::json job_rows(std::int64_t study_id);
    std::optional<std::int64_t> find_by_key(const std::string& key, const std::string& sha256);

    Store& store_;
};

// Validates a client-chosen name or key: 1..max printable ASCII characters, no spaces.
void check_token_text(const std::string& value, const std::string& field, std::size_t max_length);

}  // namespace granary::server
