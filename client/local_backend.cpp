#include "backend.hpp"
#include "api/diagnosis_service.hpp"
#include "catalog/measured_catalog.hpp"
#include "catalog/mesh_catalog.hpp"
#include "store/queue.hpp"
#include "catalog/results_report.hpp"
#include "store/store.hpp"
#include "catalog/study_catalog.hpp"

namespace granary::client {

using nlohmann::json;
using namespace granary::server;

namespace {

class LocalBackend : public Backend {
public:
    explicit LocalBackend(const std::string& db_path) : store_(db_path) {}

    json submit(const std::string& text, const std::string& file_name,
                const std::optional<std::string>& key) override {
        return StudyCatalog(store_).submit({text, file_name, key}, SubmitPolicy{});
    }
    json upload_mesh(const std::string& bytes) override { return MeshCatalog(store_).upload(bytes, MeshLimits{}); }
    json studies() override { return StudyCatalog(store_).list(); }
    json study(std::int64_t id) override { return StudyCatalog(store_).study(id); }
    json job(std::int64_t id) override { return StudyCatalog(store_).job(id); }
    json results(std::int64_t id) override { return ResultsReport::load(store_, id).to_json(); }
    std::string results_csv(std::int64_t id, const std::string& table) override {
        auto report = ResultsReport::load(store_, id);
        return table == "segregation" ? report.segregation_csv() : report.cases_csv();
    }
    std::string plot(std::int64_t id, const std::string& name, const std::string& format) override {
        return ResultsReport::load(store_, id).plot(store_, name, format);
    }
    std::string timeseries_csv(std::int64_t job_id) override { return ResultsReport::timeseries_csv(store_, job_id); }
    json cancel_job(std::int64_t id) override {
        JobQueue(store_).cancel_job(id);
        return job(id);
    }
    json retry_job(std::int64_t id) override {
        JobQueue(store_).retry_job(id);
        return job(id);
    }
    json cancel_study(std::int64_t id) override {
        int changed = JobQueue(store_).cancel_study(id);
        return {{"changed", changed}, {"study", study(id)}};
    }
    json retry_study(std::int64_t id) override {
        int changed = JobQueue(store_).retry_study(id);
        return {{"changed", changed}, {"study", study(id)}};
    }
    json upload_measured(std::int64_t study_id, const std::string& text, const std::string& format,
                         const std::string& file_name) override {
        return MeasuredCatalog(store_).upload({study_id, text, format, file_name});
    }
    json measured(std::int64_t study_id) override { return MeasuredCatalog(store_).measured(study_id); }
    json diagnose(std::int64_t study_id, const json& options, const std::optional<std::string>& key) override {
        return DiagnosisCatalog(store_).submit(study_id, options, key);
    }
    json diagnosis(std::int64_t id) override { return DiagnosisCatalog(store_).diagnosis(id); }
    std::string diagnosis_report_text(std::int64_t id) override { return DiagnosisCatalog(store_).report_text(id); }
    json diagnoses(std::int64_t study_id) override { return DiagnosisCatalog(store_).list(study_id); }
    json cancel_diagnosis(std::int64_t id) override { return DiagnosisCatalog(store_).cancel(id); }

private:
    Store store_;
};

}  // namespace

std::unique_ptr<Backend> local_backend(const std::string& db_path) { return std::make_unique<LocalBackend>(db_path); }

}  // namespace granary::client
