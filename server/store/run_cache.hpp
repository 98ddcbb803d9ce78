#pragma once
// Finished diagnosis runs that a later diagnosis reuses (schema/migrations/007_run_cache.sql):
// keyed by the case JSON (seed included) and the engine build identity, the full key compared
// on every lookup. The result is the job's own stored result, never a copy.
#include <cstdint>
#include <optional>
#include <string>

#include "silo/silo_result.hpp"
#include "store/store.hpp"

namespace granary::server {

class RunCache {
public:
    // engine_build: the identity the runs were and will be made under (silo::engine_build_identity).
    RunCache(Store& store, std::string engine_build) : store_(store), engine_build_(std::move(engine_build)) {}

    struct Hit {
        silo::SiloResult result;
        std::int64_t job_id = 0;
        std::optional<std::int64_t> diagnosis_id;   // the diagnosis that made the run
    };
    // The stored run of exactly this case JSON under this engine build, if any.
    std::optional<Hit> find(const std::string& case_json);
    // Enters the job's run when the job is done and its result was made by an attempt of a worker
    // whose engine_version is `engine_version` (this build: only then is its identity known).
    // Call inside the caller's write transaction. False when not entered.
    bool remember(std::int64_t job_id, const std::string& engine_version);

    static std::string key(const std::string& engine_build, const std::string& case_json);

private:
    Store& store_;
    std::string engine_build_;
};

}  // namespace granary::server
