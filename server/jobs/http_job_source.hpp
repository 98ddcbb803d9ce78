#pragma once
// Jobs from a granary-server over HTTP (POST /api/worker/...), so workers on other machines
// can serve one queue. Connection failures and 5xx are SourceUnavailable; 409 is a lost lease.
#include <memory>
#include <mutex>

#include "jobs/job_source.hpp"

namespace httplib {
class Client;
}

namespace granary::server {

class HttpJobSource : public JobSource {
public:
    // study_id: claim only that study's jobs.
    HttpJobSource(const std::string& server_url, std::string token, double timeout_s = 60.0,
                  std::optional<std::int64_t> study_id = std::nullopt);
    ~HttpJobSource() override;

    ClaimOutcome claim(const WorkerIdentity& who) override;
    LeaseOutcome heartbeat(const std::string& lease_token, const std::optional<ProgressReport>& progress) override;
    LeaseOutcome complete(const std::string& lease_token, const silo::SiloResult& result) override;
    LeaseOutcome store_vtk(const std::string& lease_token, const VtkArchive& archive) override;
    bool keeps_checkpoints() const override { return true; }
    LeaseOutcome store_checkpoint(const std::string& lease_token, const CheckpointUpload& checkpoint) override;
    LeaseOutcome fetch_checkpoint(const std::string& lease_token, const std::string& path, std::uint64_t max_bytes,
                                  bool& found) override;
    LeaseOutcome fail(const std::string& lease_token, const std::string& error, bool deterministic) override;
    LeaseOutcome release(const std::string& lease_token) override;
    std::optional<std::string> mesh(const std::string& sha256) override;
    std::string describe() const override { return "server " + url_; }

private:
    struct Reply {
        int status;
        nlohmann::json body;
    };
    Reply post(const std::string& path, const nlohmann::json& body);
    LeaseOutcome lease_call(const std::string& path, const nlohmann::json& body);

    std::string url_, token_;
    std::optional<std::int64_t> study_id_;
    std::mutex mutex_;   // httplib::Client serves one request at a time
    std::unique_ptr<httplib::Client> client_;
};

}  // namespace granary::server
