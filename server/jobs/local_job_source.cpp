#include "jobs/local_job_source.hpp"

#include "catalog/mesh_catalog.hpp"

namespace granary::server {

LocalJobSource::LocalJobSource(const std::string& db_path, QueueConfig config, std::optional<std::int64_t> study_id,
                               std::optional<std::int64_t> diagnosis_id)
    : store_(db_path), queue_(store_, config), study_id_(study_id), diagnosis_id_(diagnosis_id) {}

// A busy database (another process holding the write lock past the busy timeout) is a
// transient condition, like a server that does not answer.
template <class Fn>
auto LocalJobSource::locked(Fn&& fn) {
    std::lock_guard lock(mutex_);
    try {
        return fn();
    } catch (const StoreError& e) {
        int primary = e.code & 0xff;
        if (primary == 5 /* SQLITE_BUSY */ || primary == 6 /* SQLITE_LOCKED */) throw SourceUnavailable(e.what());
        throw;
    }
}

ClaimOutcome LocalJobSource::claim(const WorkerIdentity& who) {
    return locked([&] {
        ClaimOutcome out{queue_.claim(who, study_id_, diagnosis_id_), 0};
        if (!out.claim) out.unfinished = queue_.unfinished(study_id_);
        return out;
    });
}
LeaseOutcome LocalJobSource::heartbeat(const std::string& token, const std::optional<ProgressReport>& progress) {
    return locked([&] { return queue_.heartbeat(token, progress); });
}
LeaseOutcome LocalJobSource::complete(const std::string& token, const silo::SiloResult& result) {
    return locked([&] { return queue_.complete(token, result); });
}
LeaseOutcome LocalJobSource::store_vtk(const std::string& token, const VtkArchive& archive) {
    return locked([&] { return queue_.store_vtk(token, archive, kDefaultMaxVtkBytes); });
}
LeaseOutcome LocalJobSource::fail(const std::string& token, const std::string& error, bool deterministic) {
    return locked([&] { return queue_.fail(token, error, deterministic); });
}
LeaseOutcome LocalJobSource::release(const std::string& token) {
    return locked([&] { return queue_.release(token); });
}

std::optional<std::string> LocalJobSource::mesh(const std::string& sha256) {
    return locked([&] { return MeshCatalog(store_).content(sha256); });
}

}  // namespace granary::server
