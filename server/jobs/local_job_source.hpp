#pragma once
// Jobs straight from a database file on this machine; several processes may share it.
#include <cstdint>
#include <mutex>
#include <optional>

#include "jobs/job_source.hpp"
#include "store/store.hpp"

namespace granary::server {

class LocalJobSource : public JobSource {
public:
    // study_id: claim only that study's jobs (granary run); diagnosis_id: only that diagnosis's
    // runs (granary diagnose --db).
    LocalJobSource(const std::string& db_path, QueueConfig config, std::optional<std::int64_t> study_id = std::nullopt,
                   std::optional<std::int64_t> diagnosis_id = std::nullopt);

    ClaimOutcome claim(const WorkerIdentity& who) override;
    LeaseOutcome heartbeat(const std::string& lease_token, const std::optional<ProgressReport>& progress) override;
    LeaseOutcome complete(const std::string& lease_token, const silo::SiloResult& result) override;
    LeaseOutcome store_vtk(const std::string& lease_token, const VtkArchive& archive) override;
    LeaseOutcome fail(const std::string& lease_token, const std::string& error, bool deterministic) override;
    LeaseOutcome release(const std::string& lease_token) override;
    std::optional<std::string> mesh(const std::string& sha256) override;
    std::string describe() const override { return "database " + store_.path(); }

private:
    template <class Fn>
    auto locked(Fn&& fn);

    std::mutex mutex_;   // the worker's heartbeat thread shares this connection
    Store store_;
    JobQueue queue_;
    std::optional<std::int64_t> study_id_, diagnosis_id_;
};

}  // namespace granary::server
