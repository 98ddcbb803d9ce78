#pragma once
// Reading one job by its id, and the refusals every such read shares.
#include <cstdint>
#include <string>
#include <string_view>

#include "common/errors.hpp"
#include "store/store.hpp"

namespace granary::server {

// Prepares sql, whose one parameter is the job's id, and steps to the job's row; refused as
// not_found by the field job_id when there is no such job.
inline Statement job_row(Store& store, std::string_view sql, std::int64_t job_id) {
    Statement s = store.prepare(sql);
    s.bind(job_id);
    if (!s.step()) throw not_found("job_id", "no job " + std::to_string(job_id));
    return s;
}

// The refusal of what a job has only once it is done (its result, its time series).
inline ServiceError not_done_yet(std::int64_t job_id, const std::string& state) {
    return conflict("state", "job " + std::to_string(job_id) + " is " + state + "; its time series exists once it is done");
}

}  // namespace granary::server
