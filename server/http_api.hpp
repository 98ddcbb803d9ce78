#pragma once
// The JSON-over-HTTP API (server/API.md): routes, bearer-token checks for writes, strict
// request validation, and errors as {"error": {"field", "reason"}} with a 4xx status.
#include <cstddef>
#include <functional>
#include <set>
#include <string>

#include "queue.hpp"
#include "store_pool.hpp"

namespace httplib {
class Server;
struct Request;
struct Response;
}  // namespace httplib

namespace granary::server {

struct ApiConfig {
    std::string token;                          // bearer token for writes and non-loopback reads
    std::size_t max_study_bytes = 1 << 20;      // POST /api/studies
    std::size_t max_body_bytes = 64 << 20;      // any request; results carry whole time series
    QueueConfig queue;
};

class HttpApi {
public:
    HttpApi(const std::string& db_path, ApiConfig config);

    // Registers every route and the auth, error and size-limit handling on the server.
    void install(httplib::Server& server);
    // Gives jobs with expired leases back to the queue; the server calls it periodically.
    int reap_expired();

private:
    struct Query;
    using Route = std::function<void(const httplib::Request&, httplib::Response&, Store&, const Query&)>;
    void get(httplib::Server& server, const std::string& pattern, std::set<std::string> query_keys, Route route);
    void post(httplib::Server& server, const std::string& pattern, std::set<std::string> query_keys, Route route);
    std::function<void(const httplib::Request&, httplib::Response&)> wrap(std::set<std::string> query_keys,
                                                                          Route route);
    bool authorized(const httplib::Request& req) const;

    void study_routes(httplib::Server& server);
    void job_routes(httplib::Server& server);
    void diagnosis_routes(httplib::Server& server);
    void worker_routes(httplib::Server& server);
    void service_routes(httplib::Server& server);
    void page_routes(httplib::Server& server);   // the web page (server/web) and the views it draws from

    ApiConfig config_;
    StorePool pool_;
};

bool is_loopback_address(const std::string& address);

}  // namespace granary::server
