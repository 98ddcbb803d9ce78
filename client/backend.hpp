#pragma once
// What the CLI asks of Granary, answered either by a granary-server over HTTP or directly
// from a local database file (--db). Both give the same JSON as the HTTP API.
#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

namespace granary::client {

// The server could not be reached at all.
struct Unreachable : std::runtime_error {
    using std::runtime_error::runtime_error;
};

class Backend {
public:
    virtual ~Backend() = default;
    virtual nlohmann::json submit(const std::string& text, const std::string& file_name,
                                  const std::optional<std::string>& idempotency_key) = 0;
    // An STL file, stored by its SHA-256 (POST /api/meshes): {"sha256", "size_bytes", "triangles", "created"}.
    virtual nlohmann::json upload_mesh(const std::string& stl_bytes) = 0;
    virtual nlohmann::json studies() = 0;
    virtual nlohmann::json study(std::int64_t id) = 0;
    virtual nlohmann::json job(std::int64_t id) = 0;
    virtual nlohmann::json results(std::int64_t study_id) = 0;
    virtual std::string results_csv(std::int64_t study_id, const std::string& table) = 0;
    // format: "svg", "png" or "csv" (the plotted data)
    virtual std::string plot(std::int64_t study_id, const std::string& name, const std::string& format) = 0;
    virtual std::string timeseries_csv(std::int64_t job_id) = 0;
    virtual nlohmann::json cancel_job(std::int64_t id) = 0;
    virtual nlohmann::json retry_job(std::int64_t id) = 0;
    virtual nlohmann::json cancel_study(std::int64_t id) = 0;
    virtual nlohmann::json retry_study(std::int64_t id) = 0;
    // Measured data and diagnoses (format: "csv" or "json").
    virtual nlohmann::json upload_measured(std::int64_t study_id, const std::string& text, const std::string& format,
                                           const std::string& file_name) = 0;
    virtual nlohmann::json measured(std::int64_t study_id) = 0;
    virtual nlohmann::json diagnose(std::int64_t study_id, const nlohmann::json& options,
                                    const std::optional<std::string>& idempotency_key) = 0;
    virtual nlohmann::json diagnosis(std::int64_t id) = 0;
    virtual std::string diagnosis_report_text(std::int64_t id) = 0;
    virtual nlohmann::json diagnoses(std::int64_t study_id) = 0;
    virtual nlohmann::json cancel_diagnosis(std::int64_t id) = 0;
};

// Errors come back as server::ServiceError (refused) or Unreachable.
std::unique_ptr<Backend> http_backend(const std::string& server_url, const std::string& token);
std::unique_ptr<Backend> local_backend(const std::string& db_path);

}  // namespace granary::client
