#pragma once
// Persists a SiloResult: scalar columns, the segregation curve and the time series in their
// own tables, and the engine's lossless JSON record for everything else.
#include <cstdint>
#include <optional>

#include "silo/silo_result.hpp"
#include "store/store.hpp"

namespace granary::server {

class ResultStore {
public:
    explicit ResultStore(Store& store) : store_(store) {}

    // Replaces the job's result; call inside the caller's write transaction.
    void save(std::int64_t job_id, std::int64_t attempt_id, const silo::SiloResult& result);
    // The result as the runner returned it (time series re-attached); nullopt if none.
    std::optional<silo::SiloResult> load(std::int64_t job_id);

private:
    Store& store_;
};

}  // namespace granary::server
