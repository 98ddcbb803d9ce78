#include "api/http_api.hpp"

#include <httplib.h>

#include <charconv>

#include "api/authorization.hpp"
#include "api/diagnosis_service.hpp"
#include "common/digest.hpp"
#include "common/errors.hpp"
#include "http/percent_encoding.hpp"
#include "http/router.hpp"
#include "catalog/job_vtk.hpp"
#include "common/json_fields.hpp"
#include "catalog/measured_catalog.hpp"
#include "api/metrics.hpp"
#include "catalog/results_report.hpp"
#include "silo/result_json.hpp"
#include "silo/study.hpp"
#include "catalog/study_catalog.hpp"
#include "api/web_views.hpp"
#include "jobs/wire.hpp"
#include "jobs/worker.hpp"

namespace granary::server {

using nlohmann::json;
using httplib::Request;
using httplib::Response;

namespace {

int status_of(ErrorKind kind) {
    switch (kind) {
        case ErrorKind::bad_request: return 400;
        case ErrorKind::unauthorized: return 401;
        case ErrorKind::not_found: return 404;
        case ErrorKind::conflict: return 409;
        case ErrorKind::payload_too_large: return 413;
        case ErrorKind::not_implemented: return 501;
    }
    return 400;
}

void send_json(Response& res, int status, const json& body) {
    res.status = status;
    res.set_content(body.dump(2, ' ', false, json::error_handler_t::replace) + "\n", "application/json");
}

void send_error(Response& res, int status, const std::string& field, const std::string& reason) {
    send_json(res, status, error_body(field, reason));
}

std::string url_decode(const std::string& text, const std::string& field) {
    auto decoded = http::percent_decode(text, true);
    if (!decoded) throw bad_request(field, "malformed percent-encoding");
    return *decoded;
}

// "/api/studies/12": the id must be a positive decimal integer.
std::int64_t parse_id(const std::string& text, const std::string& field) {
    std::int64_t id = 0;
    auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), id);
    if (text.empty() || ec != std::errc() || end != text.data() + text.size() || id <= 0 || text[0] == '+')
        throw bad_request(field, "must be a positive integer, not '" + text.substr(0, 40) + "'");
    return id;
}

// Cancel and retry take no parameters; an empty body or {} is accepted.
void expect_empty_object(const Request& req) { FieldReader(parse_body(req.body, true), "").finish(); }

}  // namespace

// Query-string parameters, parsed from the request target itself (httplib would also merge
// form-encoded bodies into its params, and a study file sent by "curl -d" is not a query).
struct HttpApi::Query {
    std::map<std::string, std::string> values;
    std::optional<std::string> get(const std::string& key) const {
        auto it = values.find(key);
        if (it == values.end()) return std::nullopt;
        return it->second;
    }
    static Query parse(const std::string& target, const std::set<std::string>& allowed) {
        Query q;
        auto mark = target.find('?');
        if (mark == std::string::npos) return q;
        std::string rest = target.substr(mark + 1);
        std::size_t start = 0;
        while (start <= rest.size()) {
            std::size_t amp = rest.find('&', start);
            std::string pair = rest.substr(start, amp == std::string::npos ? std::string::npos : amp - start);
            if (!pair.empty()) {
                auto eq = pair.find('=');
                std::string key = url_decode(pair.substr(0, eq), "query");
                std::string value = eq == std::string::npos ? "" : url_decode(pair.substr(eq + 1), key);
                if (!allowed.count(key)) throw bad_request(key, "unknown query parameter");
                if (!q.values.emplace(key, value).second) throw bad_request(key, "given more than once");
            }
            if (amp == std::string::npos) break;
            start = amp + 1;
        }
        return q;
    }
};

HttpApi::HttpApi(const std::string& db_path, ApiConfig config) : config_(std::move(config)), pool_(db_path) {}

int HttpApi::reap_expired() {
    auto store = pool_.acquire();
    return JobQueue(*store, config_.queue).requeue_expired();
}

std::function<void(const Request&, Response&)> HttpApi::wrap(std::set<std::string> query_keys, Route route) {
    return [this, query_keys = std::move(query_keys), route = std::move(route)](const Request& req, Response& res) {
        try {
            Query query = Query::parse(req.target, query_keys);
            auto store = pool_.acquire();
            route(req, res, *store, query);
        } catch (const ServiceError& e) {
            send_error(res, status_of(e.kind), e.field, e.reason);
        } catch (const silo::StudyError& e) {
            send_error(res, 400, e.field, e.reason);
        } catch (const json::exception& e) {
            send_error(res, 400, "body", e.what());
        } catch (const StoreError& e) {
            int primary = e.code & 0xff;
            if (primary == 5 || primary == 6)   // SQLITE_BUSY / SQLITE_LOCKED: overloaded, not broken
                send_error(res, 503, "database", "busy; retry shortly");
            else
                send_error(res, 500, "database", e.what());
        } catch (const std::exception& e) {
            send_error(res, 500, "server", std::string("internal error: ") + e.what());
        }
    };
}

void HttpApi::get(http::Router& server, const std::string& pattern, std::set<std::string> query_keys,
                  Route route) {
    server.Get(pattern, wrap(std::move(query_keys), std::move(route)));
}

void HttpApi::post(http::Router& server, const std::string& pattern, std::set<std::string> query_keys,
                   Route route) {
    server.Post(pattern, wrap(std::move(query_keys), std::move(route)));
}

void HttpApi::install(http::Router& server) {
    server.set_payload_max_length(config_.max_body_bytes);

    // Writes always need the token; reads need it from outside this machine, or always with
    // protect_reads (authorization.hpp decides). The connection layer asks it before a request
    // takes a handler thread (so a flood without the token never queues before the workers'
    // heartbeats), and the router again before the routes, for any other caller of handle().
    const http::Router::HandlerWithResponse authorized = [this](const Request& req, Response& res) {
        // The page's own files hold no data (it reads through the API, asking for the token when
        // a read needs it), so they load from anywhere.
        if ((req.method == "GET" || req.method == "HEAD") && find_web_asset(req.path) != nullptr)
            return http::Router::HandlerResponse::Unhandled;
        std::vector<std::string> credentials;
        for (auto [it, end] = req.headers.equal_range("Authorization"); it != end; ++it)
            credentials.push_back(it->second);
        AuthDecision d = authorize({config_.token, config_.protect_reads}, req.method, req.path, req.remote_addr,
                                   credentials);
        if (d.allowed) return http::Router::HandlerResponse::Unhandled;
        if (d.status == 401) res.set_header("WWW-Authenticate", "Bearer");
        send_error(res, d.status, d.field, d.reason);
        return http::Router::HandlerResponse::Handled;
    };
    server.set_admission_handler(authorized);
    server.set_pre_routing_handler(authorized);

    // The router's own answers (no route, wrong method) get a JSON body too.
    server.set_error_handler(http::Router::HandlerWithResponse([](const Request& req, Response& res) {
        if (!res.body.empty()) return http::Router::HandlerResponse::Unhandled;
        switch (res.status) {
            case 404: send_error(res, 404, "path", "no endpoint " + req.method + " " + req.path); break;
            case 405: send_error(res, 405, "method", res.reason); break;
            default: send_error(res, res.status, "request", "refused (HTTP " + std::to_string(res.status) + ")"); break;
        }
        return http::Router::HandlerResponse::Handled;
    }));
    // Requests the connection layer refuses while reading them (limits, framing, deadlines).
    server.set_refusal_handler([](const Request&, Response& res, const std::string& field, const std::string& reason) {
        send_error(res, res.status, field, reason);
    });
    server.set_exception_handler([](const Request&, Response& res, std::exception_ptr ep) {
        std::string what = "unknown exception";
        try {
            if (ep) std::rethrow_exception(ep);
        } catch (const std::exception& e) {
            what = e.what();
        } catch (...) {
        }
        send_error(res, 500, "server", "internal error: " + what);
    });

    service_routes(server);
    study_routes(server);
    job_routes(server);
    diagnosis_routes(server);
    worker_routes(server);
    mesh_routes(server);
    page_routes(server);
}

// Meshes by content: the body is the STL file itself; workers fetch it back by hash.
void HttpApi::mesh_routes(http::Router& server) {
    post(server, "/api/meshes", {}, [this](const Request& req, Response& res, Store& store, const Query&) {
        json out = MeshCatalog(store).upload(req.body, config_.meshes);
        send_json(res, out["created"].get<bool>() ? 201 : 200, out);
    });
    get(server, R"(/api/meshes/([^/]+))", {}, [](const Request& req, Response& res, Store& store, const Query&) {
        const std::string sha = req.matches[1];
        if (!silo::is_sha256_hex(sha)) throw bad_request("sha256", "must be 64 lowercase hex digits");
        auto content = MeshCatalog(store).content(sha);
        if (!content) throw not_found("sha256", "no mesh " + sha);
        res.status = 200;
        res.set_content(*content, "model/stl");
    });
}

void HttpApi::service_routes(http::Router& server) {
    get(server, "/healthz", {}, [](const Request&, Response& res, Store& store, const Query&) {
        send_json(res, 200,
                  {{"status", "ok"}, {"schema_version", store.schema_version()}, {"engine_version", engine_version()}});
    });
    get(server, "/metrics", {}, [](const Request&, Response& res, Store& store, const Query&) {
        res.status = 200;
        res.set_content(prometheus_metrics(store), "text/plain; version=0.0.4");
    });
}

void HttpApi::study_routes(http::Router& server) {
    post(server, "/api/studies", {"file"}, [this](const Request& req, Response& res, Store& store, const Query& q) {
        Submission sub;
        sub.text = req.body;
        sub.source_name = q.get("file").value_or("");
        if (req.has_header("Idempotency-Key")) sub.idempotency_key = req.get_header_value("Idempotency-Key");
        SubmitPolicy policy{config_.max_study_bytes, config_.queue.max_failures, config_.meshes,
                            config_.max_particle_steps};
        json out = StudyCatalog(store).submit(sub, policy);
        send_json(res, out["created"].get<bool>() ? 201 : 200, out);
    });
    get(server, "/api/studies", {}, [](const Request&, Response& res, Store& store, const Query&) {
        send_json(res, 200, StudyCatalog(store).list());
    });
    get(server, R"(/api/studies/([^/]+))", {}, [](const Request& req, Response& res, Store& store, const Query&) {
        send_json(res, 200, StudyCatalog(store).study(parse_id(req.matches[1], "study_id")));
    });
    get(server, R"(/api/studies/([^/]+)/results)", {"format", "table"},
        [](const Request& req, Response& res, Store& store, const Query& q) {
            std::string format = q.get("format").value_or("json");
            if (format != "json" && format != "csv") throw bad_request("format", "must be json or csv");
            std::string table = q.get("table").value_or("cases");
            if (table != "cases" && table != "segregation") throw bad_request("table", "must be cases or segregation");
            if (q.get("table") && format != "csv") throw bad_request("table", "applies to format=csv only");
            auto report = ResultsReport::load(store, parse_id(req.matches[1], "study_id"));
            if (format == "json") return send_json(res, 200, report.to_json());
            res.status = 200;
            res.set_content(table == "cases" ? report.cases_csv() : report.segregation_csv(), "text/csv");
        });
    // plots/NAME.svg, .png or .csv (the plotted data), or plots/NAME?format=svg|png|csv.
    get(server, R"(/api/studies/([^/]+)/plots/([^/.]+)(?:\.([^/]+))?)", {"format"},
        [](const Request& req, Response& res, Store& store, const Query& q) {
            const std::string extension = req.matches[3];
            std::string format = q.get("format").value_or(extension.empty() ? "svg" : extension);
            if (!extension.empty() && format != extension)
                throw bad_request("format", "'" + format.substr(0, 20) + "' contradicts the path's ." + extension.substr(0, 20));
            if (!extension.empty() && extension != "svg" && extension != "png" && extension != "csv")
                throw bad_request("path", "a plot is .svg, .png or .csv, not ." + extension.substr(0, 20));
            auto report = ResultsReport::load(store, parse_id(req.matches[1], "study_id"));
            std::string body = report.plot(store, std::string(req.matches[2]), format);
            res.status = 200;
            res.set_content(body, ResultsReport::plot_content_type(format));
        });
    post(server, R"(/api/studies/([^/]+)/cancel)", {},
         [this](const Request& req, Response& res, Store& store, const Query&) {
             expect_empty_object(req);
             auto id = parse_id(req.matches[1], "study_id");
             int changed = JobQueue(store, config_.queue).cancel_study(id);
             send_json(res, 200, {{"changed", changed}, {"study", StudyCatalog(store).study(id)}});
         });
    post(server, R"(/api/studies/([^/]+)/retry)", {},
         [this](const Request& req, Response& res, Store& store, const Query&) {
             expect_empty_object(req);
             auto id = parse_id(req.matches[1], "study_id");
             int changed = JobQueue(store, config_.queue).retry_study(id);
             send_json(res, 200, {{"changed", changed}, {"study", StudyCatalog(store).study(id)}});
         });
    post(server, R"(/api/studies/([^/]+)/measured)", {"file"},
         [](const Request& req, Response& res, Store& store, const Query& q) {
             MeasuredUpload up{parse_id(req.matches[1], "study_id"), req.body,
                               MeasuredCatalog::format_of(req.get_header_value("Content-Type")), q.get("file").value_or("")};
             send_json(res, 201, MeasuredCatalog(store).upload(up));
         });
    get(server, R"(/api/studies/([^/]+)/measured)", {"version"},
        [](const Request& req, Response& res, Store& store, const Query& q) {
            std::optional<int> version;
            if (auto v = q.get("version")) version = static_cast<int>(parse_id(*v, "version"));
            send_json(res, 200, MeasuredCatalog(store).measured(parse_id(req.matches[1], "study_id"), version));
        });
    post(server, R"(/api/studies/([^/]+)/diagnose)", {}, [](const Request& req, Response& res, Store& store, const Query&) {
        std::optional<std::string> key;
        if (req.has_header("Idempotency-Key")) key = req.get_header_value("Idempotency-Key");
        json out = DiagnosisCatalog(store).submit(parse_id(req.matches[1], "study_id"), parse_body(req.body, true), key);
        send_json(res, out["created"].get<bool>() ? 202 : 200, out);
    });
    get(server, R"(/api/studies/([^/]+)/diagnoses)", {}, [](const Request& req, Response& res, Store& store, const Query&) {
        send_json(res, 200, DiagnosisCatalog(store).list(parse_id(req.matches[1], "study_id")));
    });
}

void HttpApi::diagnosis_routes(http::Router& server) {
    get(server, R"(/api/diagnoses/([^/]+))", {}, [](const Request& req, Response& res, Store& store, const Query&) {
        send_json(res, 200, DiagnosisCatalog(store).diagnosis(parse_id(req.matches[1], "diagnosis_id")));
    });
    get(server, R"(/api/diagnoses/([^/]+)/report\.txt)", {},
        [](const Request& req, Response& res, Store& store, const Query&) {
            res.status = 200;
            res.set_content(DiagnosisCatalog(store).report_text(parse_id(req.matches[1], "diagnosis_id")),
                            "text/plain; charset=utf-8");
        });
    post(server, R"(/api/diagnoses/([^/]+)/cancel)", {},
         [](const Request& req, Response& res, Store& store, const Query&) {
             expect_empty_object(req);
             send_json(res, 200, DiagnosisCatalog(store).cancel(parse_id(req.matches[1], "diagnosis_id")));
         });
}

void HttpApi::job_routes(http::Router& server) {
    get(server, R"(/api/jobs/([^/]+))", {}, [](const Request& req, Response& res, Store& store, const Query&) {
        send_json(res, 200, StudyCatalog(store).job(parse_id(req.matches[1], "job_id")));
    });
    get(server, R"(/api/jobs/([^/]+)/timeseries\.csv)", {},
        [](const Request& req, Response& res, Store& store, const Query&) {
            std::string csv = ResultsReport::timeseries_csv(store, parse_id(req.matches[1], "job_id"));
            res.status = 200;
            res.set_content(csv, "text/csv");
        });
    get(server, R"(/api/jobs/([^/]+)/vtk\.tar)", {}, [](const Request& req, Response& res, Store& store, const Query&) {
        JobVtkFile file = job_vtk_file(store, parse_id(req.matches[1], "job_id"));
        res.status = 200;
        res.set_header("Content-Disposition", "attachment; filename=\"" + file.file_name + "\"");
        res.set_content(std::move(file.content), "application/x-tar");
    });
    post(server, R"(/api/jobs/([^/]+)/cancel)", {}, [this](const Request& req, Response& res, Store& store, const Query&) {
        expect_empty_object(req);
        auto id = parse_id(req.matches[1], "job_id");
        JobQueue(store, config_.queue).cancel_job(id);
        send_json(res, 200, StudyCatalog(store).job(id));
    });
    post(server, R"(/api/jobs/([^/]+)/retry)", {}, [this](const Request& req, Response& res, Store& store, const Query&) {
        expect_empty_object(req);
        auto id = parse_id(req.matches[1], "job_id");
        JobQueue(store, config_.queue).retry_job(id);
        send_json(res, 200, StudyCatalog(store).job(id));
    });
}

void HttpApi::worker_routes(http::Router& server) {
    // 200 with the lease's state, or 409 when the lease is no longer this attempt's.
    auto lease_reply = [](Response& res, const LeaseOutcome& out) {
        if (out.held) return send_json(res, 200, {{"state", out.job_state}});
        send_error(res, 409, "lease_token", out.reason);
    };
    post(server, "/api/worker/claim", {}, [this](const Request& req, Response& res, Store& store, const Query&) {
        json body = parse_body(req.body);
        FieldReader r(body, "");
        WorkerIdentity who = wire::identity_from(r);
        auto study = r.optional_integer("study_id");
        r.finish();
        JobQueue queue(store, config_.queue);
        ClaimOutcome out{queue.claim(who, study), 0};
        if (!out.claim) out.unfinished = queue.unfinished(study);
        send_json(res, 200, wire::to_json(out));
    });
    post(server, "/api/worker/heartbeat", {},
         [this, lease_reply](const Request& req, Response& res, Store& store, const Query&) {
             json body = parse_body(req.body);
             FieldReader r(body, "");
             std::string token = r.string("lease_token", 200);
             std::optional<ProgressReport> progress;
             if (r.present("progress")) progress = wire::progress_from_json(r.object("progress"), "/progress");
             r.finish();
             lease_reply(res, JobQueue(store, config_.queue).heartbeat(token, progress));
         });
    post(server, "/api/worker/complete", {},
         [this, lease_reply](const Request& req, Response& res, Store& store, const Query&) {
             json body = parse_body(req.body);
             FieldReader r(body, "");
             std::string token = r.string("lease_token", 200);
             const json& result_json = r.object("result");
             r.finish();
             silo::SiloResult result;
             try {
                 result = silo::result_from_json(result_json);
             } catch (const std::exception& e) {
                 throw bad_request("/result", std::string("not a silo result: ") + e.what());
             }
             lease_reply(res, JobQueue(store, config_.queue).complete(token, result));
         });
    // The job's VTK series: the body is the ustar archive, what it is comes in headers. A series
    // over max_vtk_bytes (declared, with or without its body) is recorded by its size only and
    // answered 200 with kept false: the job completes all the same.
    post(server, "/api/worker/vtk", {}, [this](const Request& req, Response& res, Store& store, const Query&) {
        auto header = [&](const char* name, std::size_t max_length) {
            if (req.get_header_value_count(name) != 1)
                throw bad_request(name, "required, once");
            std::string value = req.get_header_value(name);
            if (value.size() > max_length) throw bad_request(name, "longer than " + std::to_string(max_length));
            return value;
        };
        auto count = [&](const char* name) {
            std::string text = header(name, 20);
            std::uint64_t v = 0;
            auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
            if (text.empty() || ec != std::errc() || end != text.data() + text.size())
                throw bad_request(name, "must be a non-negative integer, not '" + text + "'");
            return v;
        };
        VtkArchive archive;
        std::string token = header("X-Granary-Lease-Token", 200);
        archive.sha256 = header("X-Granary-Sha256", 64);
        archive.size_bytes = count("X-Granary-Size-Bytes");
        const std::uint64_t snapshots = count("X-Granary-Snapshots");
        if (snapshots > 10'000'000) throw bad_request("X-Granary-Snapshots", "implausibly large");
        archive.snapshots = static_cast<int>(snapshots);
        archive.content = req.body;
        bool kept = false;
        LeaseOutcome out = JobQueue(store, config_.queue).store_vtk(token, archive, config_.max_vtk_bytes, &kept);
        if (!out.held) return send_error(res, 409, "lease_token", out.reason);
        json reply{{"state", out.job_state}, {"kept", kept}, {"size_bytes", archive.size_bytes}};
        if (!kept) reply["reason"] = out.reason;
        send_json(res, 200, reply);
    });
    // The job's checkpoint, the engine's file as the body: only the latest is kept, and the
    // worker that claims the job next downloads it (its claim says "checkpoint": {sha256, size}).
    post(server, "/api/worker/checkpoint", {}, [this](const Request& req, Response& res, Store& store, const Query&) {
        auto header = [&](const char* name, std::size_t max_length) {
            if (req.get_header_value_count(name) != 1) throw bad_request(name, "required, once");
            std::string value = req.get_header_value(name);
            if (value.size() > max_length) throw bad_request(name, "longer than " + std::to_string(max_length));
            return value;
        };
        CheckpointBlob checkpoint;
        const std::string token = header("X-Granary-Lease-Token", 200);
        checkpoint.sha256 = header("X-Granary-Sha256", 64);
        const std::string size = header("X-Granary-Size-Bytes", 20);
        auto [end, ec] = std::from_chars(size.data(), size.data() + size.size(), checkpoint.size_bytes);
        if (size.empty() || ec != std::errc() || end != size.data() + size.size())
            throw bad_request("X-Granary-Size-Bytes", "must be a non-negative integer, not '" + size + "'");
        checkpoint.content = req.body;
        LeaseOutcome out =
            JobQueue(store, config_.queue).store_checkpoint(token, checkpoint, config_.max_checkpoint_bytes);
        if (!out.held) return send_error(res, 409, "lease_token", out.reason);
        send_json(res, 200, {{"state", out.job_state}, {"sha256", checkpoint.sha256}, {"size_bytes", checkpoint.size_bytes}});
    });
    post(server, "/api/worker/checkpoint/fetch", {},
         [this](const Request& req, Response& res, Store& store, const Query&) {
             json body = parse_body(req.body);
             FieldReader r(body, "");
             std::string token = r.string("lease_token", 200);
             r.finish();
             std::optional<CheckpointBlob> checkpoint;
             LeaseOutcome out = JobQueue(store, config_.queue).fetch_checkpoint(token, checkpoint);
             if (!out.held) return send_error(res, 409, "lease_token", out.reason);
             if (!checkpoint) return send_error(res, 404, "checkpoint", "the job has no stored checkpoint");
             res.status = 200;
             res.set_header("X-Granary-Sha256", checkpoint->sha256);
             res.set_content(std::move(checkpoint->content), "application/octet-stream");
         });
    post(server, "/api/worker/fail", {},
         [this, lease_reply](const Request& req, Response& res, Store& store, const Query&) {
             json body = parse_body(req.body);
             FieldReader r(body, "");
             std::string token = r.string("lease_token", 200);
             std::string error = r.string("error", 8000);
             bool deterministic = r.boolean("deterministic");
             r.finish();
             lease_reply(res, JobQueue(store, config_.queue).fail(token, error, deterministic));
         });
    post(server, "/api/worker/release", {},
         [this, lease_reply](const Request& req, Response& res, Store& store, const Query&) {
             json body = parse_body(req.body);
             FieldReader r(body, "");
             std::string token = r.string("lease_token", 200);
             r.finish();
             lease_reply(res, JobQueue(store, config_.queue).release(token));
         });
}

void HttpApi::page_routes(http::Router& server) {
    // The page's files, from memory; "/" is index.html.
    auto serve = [](const Request& req, Response& res, Store&, const Query&) {
        const WebAsset* asset = find_web_asset(req.path);
        if (!asset) return send_error(res, 404, "path", "no endpoint " + req.method + " " + req.path);
        res.status = 200;
        res.set_header("Content-Security-Policy", std::string(web_content_security_policy()));
        res.set_header("X-Content-Type-Options", "nosniff");
        res.set_header("Referrer-Policy", "no-referrer");
        res.set_header("Cache-Control", "no-cache");
        res.set_content(std::string(asset->body), std::string(asset->content_type));
    };
    get(server, "/", {}, serve);
    get(server, R"(/[a-z0-9_-]+\.(?:html|js|css|svg))", {}, serve);
    get(server, R"(/api/studies/([^/]+)/matrix)", {}, [](const Request& req, Response& res, Store& store, const Query&) {
        send_json(res, 200, study_matrix_json(store, parse_id(req.matches[1], "study_id")));
    });
    get(server, R"(/api/jobs/([^/]+)/series)", {}, [](const Request& req, Response& res, Store& store, const Query&) {
        send_json(res, 200, job_series_json(store, parse_id(req.matches[1], "job_id")));
    });
}

}  // namespace granary::server
