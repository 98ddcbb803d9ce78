#pragma once
// The JSON-over-HTTP API (server/API.md): routes, bearer-token checks for writes, strict
// request validation, and errors as {"error": {"field", "reason"}} with a 4xx status.
#include <cstddef>
#include <functional>
#include <set>
#include <string>

#include "api/authorization.hpp"
#include "catalog/mesh_catalog.hpp"
#include "store/queue.hpp"
#include "silo/study.hpp"
#include "store/store_pool.hpp"

namespace httplib {
struct Request;
struct Response;
}  // namespace httplib

namespace granary::server::http {
class Router;
}

namespace granary::server {

struct ApiConfig {
    std::string token;                          // bearer token for writes and non-loopback reads
    bool protect_reads = false;                 // reads need the token from loopback too (reverse proxy)
    double max_particle_steps = silo::kDefaultMaxParticleSteps;   // per case, at submission
    std::size_t max_study_bytes = 1 << 20;      // POST /api/studies
    std::size_t max_body_bytes = 64 << 20;      // any request; results carry whole time series
    std::uint64_t max_vtk_bytes = kDefaultMaxVtkBytes;   // a job's VTK series; over it only its size is kept
    MeshLimits meshes;                          // POST /api/meshes and inline meshes of a study
    QueueConfig queue;
};

class HttpApi {
public:
    HttpApi(const std::string& db_path, ApiConfig config);

    // Registers every route and the auth, error and size-limit handling on the router
    // (server/http/router.hpp), which the connection layer (server/http/http_server.hpp) serves.
    void install(http::Router& server);
    // Gives jobs with expired leases back to the queue; the server calls it periodically.
    int reap_expired();

private:
    struct Query;
    using Route = std::function<void(const httplib::Request&, httplib::Response&, Store&, const Query&)>;
    void get(http::Router& server, const std::string& pattern, std::set<std::string> query_keys, Route route);
    void post(http::Router& server, const std::string& pattern, std::set<std::string> query_keys, Route route);
    std::function<void(const httplib::Request&, httplib::Response&)> wrap(std::set<std::string> query_keys,
                                                                          Route route);

    void study_routes(http::Router& server);
    void job_routes(http::Router& server);
    void diagnosis_routes(http::Router& server);
    void worker_routes(http::Router& server);
    void service_routes(http::Router& server);
    void mesh_routes(http::Router& server);
    void page_routes(http::Router& server);   // the web page (server/web) and the views it draws from

    ApiConfig config_;
    StorePool pool_;
};

}  // namespace granary::server
