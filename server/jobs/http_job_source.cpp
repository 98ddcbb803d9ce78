#include "jobs/http_job_source.hpp"

#include <httplib.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <memory>
#include <vector>

#include "silo/result_json.hpp"
#include "silo/study.hpp"
#include "jobs/wire.hpp"

namespace granary::server {

using nlohmann::json;

HttpJobSource::HttpJobSource(const std::string& server_url, std::string token, double timeout_s,
                             std::optional<std::int64_t> study_id)
    : url_(server_url), token_(std::move(token)), study_id_(study_id), client_(std::make_unique<httplib::Client>(server_url)) {
    if (!client_->is_valid()) throw SourceRefused("invalid server URL '" + server_url + "'");
    auto seconds = std::chrono::duration<double>(timeout_s);
    client_->set_connection_timeout(std::chrono::duration_cast<std::chrono::microseconds>(seconds / 6));
    client_->set_read_timeout(std::chrono::duration_cast<std::chrono::microseconds>(seconds));
    client_->set_write_timeout(std::chrono::duration_cast<std::chrono::microseconds>(seconds));
    if (!token_.empty()) client_->set_bearer_token_auth(token_.c_str());
}

HttpJobSource::~HttpJobSource() = default;

HttpJobSource::Reply HttpJobSource::post(const std::string& path, const json& body) {
    std::lock_guard lock(mutex_);
    auto res = client_->Post(path.c_str(), body.dump(-1, ' ', false, json::error_handler_t::replace),
                             "application/json");
    if (!res) throw SourceUnavailable(url_ + path + ": " + httplib::to_string(res.error()));
    Reply reply{res->status, json()};
    if (!res->body.empty()) reply.body = json::parse(res->body, nullptr, false);
    if (res->status >= 500) throw SourceUnavailable(url_ + path + ": HTTP " + std::to_string(res->status));
    if (res->status >= 400 && res->status != 409) {
        std::string reason = res->body;
        if (reply.body.is_object() && reply.body.contains("error"))
            reason = reply.body["error"].value("field", "") + ": " + reply.body["error"].value("reason", "");
        throw SourceRefused(url_ + path + ": HTTP " + std::to_string(res->status) + " " + reason);
    }
    return reply;
}

LeaseOutcome HttpJobSource::lease_call(const std::string& path, const json& body) {
    Reply reply = post(path, body);
    LeaseOutcome out;
    out.held = reply.status != 409;
    if (reply.body.is_object()) {
        out.job_state = reply.body.value("state", "");
        if (!out.held && reply.body.contains("error")) out.reason = reply.body["error"].value("reason", "lease lost");
    }
    return out;
}

ClaimOutcome HttpJobSource::claim(const WorkerIdentity& who) {
    json body = wire::to_json(who);
    if (study_id_) body["study_id"] = *study_id_;
    Reply reply = post("/api/worker/claim", body);
    try {
        return wire::claim_outcome_from_json(reply.body);
    } catch (const std::exception& e) {
        throw SourceRefused("server sent a malformed claim: " + std::string(e.what()));
    }
}

LeaseOutcome HttpJobSource::heartbeat(const std::string& token, const std::optional<ProgressReport>& progress) {
    json body{{"lease_token", token}};
    if (progress) body["progress"] = wire::to_json(*progress);
    return lease_call("/api/worker/heartbeat", body);
}

LeaseOutcome HttpJobSource::complete(const std::string& token, const silo::SiloResult& result) {
    return lease_call("/api/worker/complete", {{"lease_token", token}, {"result", silo::result_to_json(result)}});
}

// The archive is the body; what it is travels in headers. A body the server's connection layer
// refuses as larger than any request may be (413) is declared again without it, so that the
// job still records the series' size and why it was not kept.
LeaseOutcome HttpJobSource::store_vtk(const std::string& token, const VtkArchive& archive) {
    auto send = [&](const std::string& body) {
        httplib::Headers headers{{"X-Granary-Lease-Token", token},
                                 {"X-Granary-Sha256", archive.sha256},
                                 {"X-Granary-Size-Bytes", std::to_string(archive.size_bytes)},
                                 {"X-Granary-Snapshots", std::to_string(archive.snapshots)}};
        std::lock_guard lock(mutex_);
        auto res = client_->Post("/api/worker/vtk", headers, body, "application/x-tar");
        if (!res) throw SourceUnavailable(url_ + "/api/worker/vtk: " + httplib::to_string(res.error()));
        return std::move(*res);
    };
    httplib::Response res = send(archive.content);
    if (res.status == 413 && !archive.content.empty()) res = send("");
    json body = json::parse(res.body, nullptr, false);
    auto reason = [&] {
        if (body.is_object() && body.contains("error") && body["error"].is_object())
            return body["error"].value("field", "") + ": " + body["error"].value("reason", "");
        return res.body.substr(0, 200);
    };
    if (res.status >= 500) throw SourceUnavailable(url_ + "/api/worker/vtk: HTTP " + std::to_string(res.status));
    LeaseOutcome out;
    out.held = res.status != 409;
    if (res.status == 409) {
        out.reason = reason();
        return out;
    }
    if (res.status != 200)
        throw SourceRefused(url_ + "/api/worker/vtk: HTTP " + std::to_string(res.status) + " " + reason());
    if (body.is_object()) {
        out.job_state = body.value("state", "");
        if (!body.value("kept", false)) out.reason = body.value("reason", "not kept");
    }
    return out;
}

// Like the VTK series: the checkpoint is the body, its hash and size travel in headers. The body
// is streamed from the open file in chunks of 1 MiB.
LeaseOutcome HttpJobSource::store_checkpoint(const std::string& token, const CheckpointUpload& checkpoint) {
    const std::string path = "/api/worker/checkpoint";
    httplib::Headers headers{{"X-Granary-Lease-Token", token},
                             {"X-Granary-Sha256", checkpoint.digest.sha256},
                             {"X-Granary-Size-Bytes", std::to_string(checkpoint.digest.size_bytes)}};
    auto chunk = std::make_shared<std::vector<char>>(std::size_t{1} << 20);
    std::istream& in = checkpoint.content;
    const std::uint64_t size = checkpoint.digest.size_bytes;
    auto provide = [&in, chunk, size](std::size_t offset, std::size_t length, httplib::DataSink& sink) {
        // httplib asks for the rest from `offset`; give it one chunk at a time, in order.
        const std::size_t n = std::min<std::size_t>({length, chunk->size(), static_cast<std::size_t>(size - offset)});
        if (static_cast<std::uint64_t>(in.tellg()) != offset) in.seekg(static_cast<std::streamoff>(offset));
        in.read(chunk->data(), static_cast<std::streamsize>(n));
        if (static_cast<std::size_t>(in.gcount()) != n) return false;  // the file got shorter: abandoned
        return sink.write(chunk->data(), n);
    };
    std::lock_guard lock(mutex_);
    auto res = client_->Post(path.c_str(), headers, static_cast<std::size_t>(size), provide, "application/octet-stream");
    if (!res) throw SourceUnavailable(url_ + path + ": " + httplib::to_string(res.error()));
    if (res->status >= 500) throw SourceUnavailable(url_ + path + ": HTTP " + std::to_string(res->status));
    json body = json::parse(res->body, nullptr, false);
    std::string reason = res->body.substr(0, 200);
    if (body.is_object() && body.contains("error") && body["error"].is_object())
        reason = body["error"].value("field", "") + ": " + body["error"].value("reason", "");
    LeaseOutcome out;
    out.held = res->status != 409;
    if (res->status == 409) {
        out.reason = reason;
        return out;
    }
    if (res->status != 200) throw SourceRefused(url_ + path + ": HTTP " + std::to_string(res->status) + " " + reason);
    out.job_state = body.is_object() ? body.value("state", "") : "";
    return out;
}

// The body goes to the file as it arrives (a 200); an error's body (short) is kept for its reason.
LeaseOutcome HttpJobSource::fetch_checkpoint(const std::string& token, const std::string& file_path,
                                             std::uint64_t max_bytes, bool& found) {
    found = false;
    const std::string path = "/api/worker/checkpoint/fetch";
    std::ofstream file;
    std::string error_body;
    std::uint64_t received = 0;
    int status = 0;
    httplib::Request req;
    req.method = "POST";
    req.path = path;
    req.headers = {{"Content-Type", "application/json"}};
    req.body = json{{"lease_token", token}}.dump();
    req.response_handler = [&](const httplib::Response& r) {
        status = r.status;
        if (status == 200) file.open(file_path, std::ios::binary | std::ios::trunc);
        return status != 200 || file.good();
    };
    req.content_receiver = [&](const char* data, std::size_t n, std::uint64_t, std::uint64_t) {
        received += n;
        if (status != 200) {
            if (error_body.size() < 4096) error_body.append(data, std::min<std::size_t>(n, 4096 - error_body.size()));
            return true;
        }
        if (received > max_bytes) return false;  // more than the claim announced: abandoned
        file.write(data, static_cast<std::streamsize>(n));
        return file.good();
    };
    httplib::Response res;
    httplib::Error error = httplib::Error::Success;
    bool sent;
    {
        std::lock_guard lock(mutex_);
        sent = client_->send(req, res, error);
    }
    file.close();
    if (!sent) {
        std::error_code ec;
        std::filesystem::remove(file_path, ec);
        if (status == 200 && received > max_bytes)
            throw SourceRefused(url_ + path + ": the checkpoint is longer than the " + std::to_string(max_bytes) +
                                " bytes its claim announced");
        if (status == 200 && error == httplib::Error::Canceled) throw std::runtime_error("cannot write " + file_path);
        throw SourceUnavailable(url_ + path + ": " + httplib::to_string(error));
    }
    if (status >= 500) throw SourceUnavailable(url_ + path + ": HTTP " + std::to_string(status));
    LeaseOutcome out;
    out.held = status != 409;
    if (status == 409) {
        json body = json::parse(error_body, nullptr, false);
        out.reason = body.is_object() && body.contains("error") ? body["error"].value("reason", "lease lost") : "lease lost";
        return out;
    }
    if (status == 404) return out;   // the job has no checkpoint
    if (status != 200) throw SourceRefused(url_ + path + ": HTTP " + std::to_string(status));
    found = true;
    return out;
}

LeaseOutcome HttpJobSource::fail(const std::string& token, const std::string& error, bool deterministic) {
    return lease_call("/api/worker/fail", {{"lease_token", token}, {"error", error}, {"deterministic", deterministic}});
}

LeaseOutcome HttpJobSource::release(const std::string& token) {
    return lease_call("/api/worker/release", {{"lease_token", token}});
}

std::optional<std::string> HttpJobSource::mesh(const std::string& sha256) {
    const std::string path = "/api/meshes/" + sha256;
    std::lock_guard lock(mutex_);
    auto res = client_->Get(path.c_str());
    if (!res) throw SourceUnavailable(url_ + path + ": " + httplib::to_string(res.error()));
    if (res->status >= 500) throw SourceUnavailable(url_ + path + ": HTTP " + std::to_string(res->status));
    if (res->status == 404) return std::nullopt;
    if (res->status != 200) throw SourceRefused(url_ + path + ": HTTP " + std::to_string(res->status));
    return std::move(res->body);
}

}  // namespace granary::server
