#pragma once
// Where a worker gets jobs and reports back: a local database file or a server over HTTP.
// The worker loop is the same for both.
#include <cstdint>
#include <istream>
#include <optional>
#include <stdexcept>
#include <string>

#include "common/sha256.hpp"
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

// A checkpoint as a worker uploads it: read in chunks from a file opened once (the engine may
// replace the file by a rename meanwhile: this one stays whole), never held in memory whole; a
// thesis-scale checkpoint is some 60 MB, half as much again as the run it belongs to holds.
struct CheckpointUpload {
    std::istream& content;  // at its start
    FileDigest digest;      // of content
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
    // Whether the source keeps checkpoints itself (a server: the job's next attempt may run on
    // another machine). A source that does not leaves them in the worker's checkpoint directory.
    virtual bool keeps_checkpoints() const { return false; }
    // Replaces the job's stored checkpoint. SourceRefused when it is refused (too large, bad hash).
    virtual LeaseOutcome store_checkpoint(const std::string& lease_token, const CheckpointUpload& checkpoint) {
        (void)lease_token;
        (void)checkpoint;
        return {true, describe() + " keeps no checkpoints", ""};
    }
    // Writes the job's stored checkpoint to `path` as it arrives, unchecked (the worker checks the
    // hash), at most `max_bytes` of it; found = false when there is none.
    virtual LeaseOutcome fetch_checkpoint(const std::string& lease_token, const std::string& path,
                                          std::uint64_t max_bytes, bool& found) {
        (void)lease_token, (void)path, (void)max_bytes;
        found = false;
        return {true, "", ""};
    }
    virtual LeaseOutcome fail(const std::string& lease_token, const std::string& error, bool deterministic) = 0;
    virtual LeaseOutcome release(const std::string& lease_token) = 0;
    // The stored bytes of the mesh with this SHA-256, unchecked (the worker checks the hash);
    // nullopt when the source has no such mesh.
    virtual std::optional<std::string> mesh(const std::string& sha256) = 0;
    virtual std::string describe() const = 0;   // for log lines
};

}  // namespace granary::server
