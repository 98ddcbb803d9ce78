#include <httplib.h>

#include <chrono>
#include <thread>

#include "backend.hpp"
#include "common/errors.hpp"

namespace granary::client {

using nlohmann::json;
using server::ErrorKind;
using server::ServiceError;

namespace {

ErrorKind kind_of(int status) {
    switch (status) {
        case 401:
        case 403: return ErrorKind::unauthorized;
        case 404: return ErrorKind::not_found;
        case 409: return ErrorKind::conflict;
        case 413: return ErrorKind::payload_too_large;
        case 501: return ErrorKind::not_implemented;
        default: return ErrorKind::bad_request;
    }
}

class HttpBackend : public Backend {
public:
    HttpBackend(const std::string& url, const std::string& token) : url_(url), client_(url) {
        if (!client_.is_valid()) throw std::runtime_error("invalid server URL '" + url + "'");
        client_.set_connection_timeout(5, 0);
        client_.set_read_timeout(120, 0);
        client_.set_write_timeout(60, 0);
        if (!token.empty()) client_.set_bearer_token_auth(token.c_str());
    }

    json submit(const std::string& text, const std::string& file_name,
                const std::optional<std::string>& key) override {
        std::string path = "/api/studies";
        if (!file_name.empty()) path += "?file=" + httplib::detail::encode_query_param(file_name);
        return post_keyed(path, key, text);
    }
    json upload_mesh(const std::string& bytes) override {
        return as_json(checked(client_.Post("/api/meshes", bytes, "model/stl"), "/api/meshes"));
    }
    json studies() override { return get_json("/api/studies"); }
    json study(std::int64_t id) override { return get_json("/api/studies/" + std::to_string(id)); }
    json job(std::int64_t id) override { return get_json("/api/jobs/" + std::to_string(id)); }
    json results(std::int64_t id) override { return get_json("/api/studies/" + std::to_string(id) + "/results"); }
    std::string results_csv(std::int64_t id, const std::string& table) override {
        return get("/api/studies/" + std::to_string(id) + "/results?format=csv&table=" + table);
    }
    std::string plot(std::int64_t id, const std::string& name, const std::string& format) override {
        return get("/api/studies/" + std::to_string(id) + "/plots/" + name + "." + format);
    }
    std::string timeseries_csv(std::int64_t id) override {
        return get("/api/jobs/" + std::to_string(id) + "/timeseries.csv");
    }
    json cancel_job(std::int64_t id) override { return post_json("/api/jobs/" + std::to_string(id) + "/cancel"); }
    json retry_job(std::int64_t id) override { return post_json("/api/jobs/" + std::to_string(id) + "/retry"); }
    json cancel_study(std::int64_t id) override {
        return post_json("/api/studies/" + std::to_string(id) + "/cancel");
    }
    json retry_study(std::int64_t id) override { return post_json("/api/studies/" + std::to_string(id) + "/retry"); }
    json upload_measured(std::int64_t study_id, const std::string& text, const std::string& format,
                         const std::string& file_name) override {
        std::string path = "/api/studies/" + std::to_string(study_id) + "/measured";
        if (!file_name.empty()) path += "?file=" + httplib::detail::encode_query_param(file_name);
        return as_json(checked(client_.Post(path.c_str(), text, format == "csv" ? "text/csv" : "application/json"), path));
    }
    json measured(std::int64_t study_id) override {
        return get_json("/api/studies/" + std::to_string(study_id) + "/measured");
    }
    json diagnose(std::int64_t study_id, const json& options, const std::optional<std::string>& key) override {
        return post_keyed("/api/studies/" + std::to_string(study_id) + "/diagnose", key, options.dump());
    }
    json diagnosis(std::int64_t id) override { return get_json("/api/diagnoses/" + std::to_string(id)); }
    std::string diagnosis_report_text(std::int64_t id) override {
        return get("/api/diagnoses/" + std::to_string(id) + "/report.txt");
    }
    json diagnoses(std::int64_t study_id) override {
        return get_json("/api/studies/" + std::to_string(study_id) + "/diagnoses");
    }
    json cancel_diagnosis(std::int64_t id) override { return post_json("/api/diagnoses/" + std::to_string(id) + "/cancel"); }

private:
    // The key makes a retry after a lost reply safe: the server acts on the request once.
    json post_keyed(const std::string& path, const std::optional<std::string>& key, const std::string& body) {
        httplib::Headers headers;
        if (key) headers.emplace("Idempotency-Key", *key);
        for (int attempt = 1;; ++attempt) {
            auto res = client_.Post(path.c_str(), headers, body, "application/json");
            if (res || attempt == 3 || !key) return as_json(checked(res, path));
            std::this_thread::sleep_for(std::chrono::milliseconds(500 * attempt));
        }
    }
    std::string checked(const httplib::Result& res, const std::string& path) {
        if (!res) throw Unreachable("cannot reach " + url_ + " (" + httplib::to_string(res.error()) + ")");
        if (res->status < 400) return res->body;
        json body = json::parse(res->body, nullptr, false);
        if (body.is_object() && body.contains("error") && body["error"].is_object())
            throw ServiceError(kind_of(res->status), body["error"].value("field", ""),
                               body["error"].value("reason", ""));
        throw ServiceError(kind_of(res->status), "", "HTTP " + std::to_string(res->status) + " from " + path);
    }
    static json as_json(const std::string& text) {
        json j = json::parse(text, nullptr, false);
        if (j.is_discarded()) throw std::runtime_error("the server sent malformed JSON");
        return j;
    }
    std::string get(const std::string& path) { return checked(client_.Get(path.c_str()), path); }
    json get_json(const std::string& path) { return as_json(get(path)); }
    json post_json(const std::string& path) {
        return as_json(checked(client_.Post(path.c_str(), "{}", "application/json"), path));
    }

    std::string url_;
    httplib::Client client_;
};

}  // namespace

std::unique_ptr<Backend> http_backend(const std::string& url, const std::string& token) {
    return std::make_unique<HttpBackend>(url, token);
}

}  // namespace granary::client
