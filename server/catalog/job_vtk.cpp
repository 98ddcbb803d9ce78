#include "catalog/job_vtk.hpp"

#include <cctype>

#include "common/errors.hpp"

namespace granary::server {

using nlohmann::json;

void add_job_vtk(Store& store, std::int64_t job_id, json& job) {
    Statement s = store.prepare("SELECT size_bytes, snapshots, refusal FROM job_vtk WHERE job_id = ?");
    s.bind(job_id);
    job["vtk"] = nullptr;
    job["vtk_refused"] = nullptr;
    if (!s.step()) return;
    if (s.is_null(2))
        job["vtk"] = {{"size_bytes", s.integer(0)}, {"snapshots", s.integer(1)}};
    else
        job["vtk_refused"] = {{"size_bytes", s.integer(0)}, {"reason", s.text(2)}};
}

JobVtkFile job_vtk_file(Store& store, std::int64_t job_id) {
    return store.read([&] {
        Statement j = store.prepare("SELECT case_name, replicate FROM jobs WHERE id = ?");
        j.bind(job_id);
        if (!j.step()) throw not_found("job_id", "no job " + std::to_string(job_id));
        // The case name is the user's; the header gets only characters that need no quoting.
        std::string name = j.text(0);
        for (char& ch : name)
            if (!(std::isalnum(static_cast<unsigned char>(ch)) || ch == '-' || ch == '_' || ch == '.')) ch = '_';
        JobVtkFile file{name + "_r" + std::to_string(j.integer(1)) + "-vtk.tar", ""};
        Statement s = store.prepare("SELECT bytes, refusal FROM job_vtk WHERE job_id = ?");
        s.bind(job_id);
        if (!s.step())
            throw not_found("vtk", "job " + std::to_string(job_id) +
                                       " has no VTK series (its case has run.vtk_interval_s = 0, or it is not done)");
        if (s.is_null(0)) throw not_found("vtk", "job " + std::to_string(job_id) + ": " + s.text(1));
        file.content = s.blob(0);
        return file;
    });
}

}  // namespace granary::server
