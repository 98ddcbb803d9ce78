#include "http_api.hpp"

#include <httplib.h>

#include <charconv>

#include "diagnosis_service.hpp"
#include "digest.hpp"
#include "errors.hpp"
#include "json_fields.hpp"
#include "measured_catalog.hpp"
#include "metrics.hpp"
#include "results_report.hpp"
#include "silo/study.hpp"
#include "study_catalog.hpp"
#include "wire.hpp"
#include "worker.hpp"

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

int hex_value(char c) {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

std::string url_decode(const std::string& text, const std::string& field) {
    std::string out;
    for (std::size_t i = 0; i < text.size(); ++i) {
        if (text[i] == '+') {
            out.push_back(' ');
        } else if (text[i] == '%') {
            int hi = i + 2 < text.size() ? hex_value(text[i + 1]) : -1;
            int lo = i + 2 < text.size() ? hex_value(text[i + 2]) : -1;
            if (hi < 0 || lo < 0) throw bad_request(field, "malformed percent-encoding");
            out.push_back(static_cast<char>(hi * 16 + lo));
            i += 2;
        } else {
            out.push_back(text[i]);
        }
    }
    return out;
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

bool is_loopback_address(const std::string& a) {
    return a.rfind("127.", 0) == 0 || a == "::1" || a.rfind("::ffff:127.", 0) == 0;
}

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

bool HttpApi::authorized(const Request& req) const {
    const std::string header = req.get_header_value("Authorization");
    const std::string prefix = "Bearer ";
    if (config_.token.empty() || header.rfind(prefix, 0) != 0) return false;
    return constant_time_equal(header.substr(prefix.size()), config_.token);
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

void HttpApi::get(httplib::Server& server, const std::string& pattern, std::set<std::string> query_keys,
                  Route route) {
    server.Get(pattern, wrap(std::move(query_keys), std::move(route)));
}

void HttpApi::post(httplib::Server& server, const std::string& pattern, std::set<std::string> query_keys,
                   Route route) {
    server.Post(pattern, wrap(std::move(query_keys), std::move(route)));
}

void HttpApi::install(httplib::Server& server) {
    server.set_payload_max_length(config_.max_body_bytes);

    // Writes always need the token; reads need it only from outside this machine.
    server.set_pre_routing_handler([this](const Request& req, Response& res) {
        bool read = req.method == "GET" || req.method == "HEAD";
        if (req.path == "/healthz" || (read && is_loopback_address(req.remote_addr)) || authorized(req))
            return httplib::Server::HandlerResponse::Unhandled;
        res.set_header("WWW-Authenticate", "Bearer");
        send_error(res, 401, "Authorization",
                   req.has_header("Authorization") ? "wrong bearer token"
                                                   : "missing 'Authorization: Bearer <token>' (the server's "
                                                     "GRANARY_TOKEN)");
        return httplib::Server::HandlerResponse::Handled;
    });

    // httplib's own refusals (no route, body too large, unparsable request) get a JSON body too.
    server.set_error_handler(httplib::Server::HandlerWithResponse([this](const Request& req, Response& res) {
        if (!res.body.empty()) return httplib::Server::HandlerResponse::Unhandled;
        switch (res.status) {
            case 404: send_error(res, 404, "path", "no endpoint " + req.method + " " + req.path); break;
            case 413:
                send_error(res, 413, "body",
                           "request body is larger than " + std::to_string(config_.max_body_bytes) + " bytes");
                break;
            case 400: send_error(res, 400, "request", "malformed HTTP request"); break;
            default: send_error(res, res.status, "request", "refused (HTTP " + std::to_string(res.status) + ")"); break;
        }
        return httplib::Server::HandlerResponse::Handled;
    }));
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
}

void HttpApi::service_routes(httplib::Server& server) {
    get(server, "/healthz", {}, [](const Request&, Response& res, Store& store, const Query&) {
        send_json(res, 200,
                  {{"status", "ok"}, {"schema_version", store.schema_version()}, {"engine_version", engine_version()}});
    });
    get(server, "/metrics", {}, [](const Request&, Response& res, Store& store, const Query&) {
        res.status = 200;
        res.set_content(prometheus_metrics(store), "text/plain; version=0.0.4");
    });
}

void HttpApi::study_routes(httplib::Server& server) {
    post(server, "/api/studies", {"file"}, [this](const Request& req, Response& res, Store& store, const Query& q) {
        Submission sub;
        sub.text = req.body;
        sub.source_name = q.get("file").value_or("");
        if (req.has_header("Idempotency-Key")) sub.idempotency_key = req.get_header_value("Idempotency-Key");
        SubmitPolicy policy{config_.max_study_bytes, config_.queue.max_failures};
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

void HttpApi::diagnosis_routes(httplib::Server& server) {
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

void HttpApi::job_routes(httplib::Server& server) {
    get(server, R"(/api/jobs/([^/]+))", {}, [](const Request& req, Response& res, Store& store, const Query&) {
        send_json(res, 200, StudyCatalog(store).job(parse_id(req.matches[1], "job_id")));
    });
    get(server, R"(/api/jobs/([^/]+)/timeseries\.csv)", {},
        [](const Request& req, Response& res, Store& store, const Query&) {
            std::string csv = ResultsReport::timeseries_csv(store, parse_id(req.matches[1], "job_id"));
            res.status = 200;
            res.set_content(csv, "text/csv");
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

void HttpApi::worker_routes(httplib::Server& server) {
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

}  // namespace granary::server
