#pragma once
// Where a worker gets jobs and reports back: a local database file or a server over HTTP.
// The worker loop is the same for both.
#include <optional>
#include <stdexcept>
#include <string>

#include "store/queue.hpp"
#include "silo/silo_result.hpp"

namespace granary::server {

// The source cannot be reached right now (server down, network): try again later.
struct SourceUnavailable : std::runtime_error {
    using std::runtime_error::runtime_error;
};
// The source refused the request (bad token, malformed request): retrying will not help.
struct SourceRefused : std::runtime_error {
    using std::runtime_error::runtime_error;
};

// A claim, or none and how many jobs are still queued (backing off) or running elsewhere:
// a crashed worker's job becomes claimable again when its lease expires.
struct ClaimOutcome {
    std::optional<Claim> claim;
    int unfinished = 0;
};

class JobSource {
public:
    virtual ~JobSource() = default;
    virtual ClaimOutcome claim(const WorkerIdentity& who) = 0;
    virtual LeaseOutcome heartbeat(const std::string& lease_token, const std::optional<ProgressReport>& progress) = 0;
    virtual LeaseOutcome complete(const std::string& lease_token, const silo::SiloResult& result) = 0;
    // Hands over the job's VTK series, before complete. out.reason is set when the source kept
    // only its size (too large). A source that keeps no series says so in out.reason.
    virtual LeaseOutcome store_vtk(const std::string& lease_token, const VtkArchive& archive) {
        (void)lease_token;
        (void)archive;
        return {true, describe() + " keeps no VTK series", ""};
    }
    virtual LeaseOutcome fail(const std::string& lease_token, const std::string& error, bool deterministic) = 0;
    virtual LeaseOutcome release(const std::string& lease_token) = 0;
    // The stored bytes of the mesh with this SHA-256, unchecked (the worker checks the hash);
    // nullopt when the source has no such mesh.
    virtual std::optional<std::string> mesh(const std::string& sha256) = 0;
    virtual std::string describe() const = 0;   // for log lines
};

}  // namespace granary::server
