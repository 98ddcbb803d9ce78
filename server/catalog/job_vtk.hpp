#pragma once
// Reading a job's kept VTK series (table job_vtk, schema/migrations/005_job_vtk.sql); the queue
// writes it (JobQueue::store_vtk).
#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "store/store.hpp"

namespace granary::server {

// For GET /api/jobs/{id}: "vtk" {"size_bytes", "snapshots"} or null, and "vtk_refused"
// {"size_bytes", "reason"} when the series was too large to keep, else null. Plain statements:
// call inside the caller's read.
void add_job_vtk(Store& store, std::int64_t job_id, nlohmann::json& job);

struct JobVtkFile {
    std::string file_name;   // CASE_rN-vtk.tar
    std::string content;     // the ustar archive
};
// Throws ServiceError not_found naming "job_id" (no such job) or "vtk" (no series kept, and why).
JobVtkFile job_vtk_file(Store& store, std::int64_t job_id);

}  // namespace granary::server
