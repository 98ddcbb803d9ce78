#pragma once
// The HTTP API served from a thread of the test process, on a free loopback port, by the
// same connection layer as granary-server.
#include <httplib.h>

#include <thread>

#include "http/http_server.hpp"
#include "api/http_api.hpp"
#include "test_env.hpp"

namespace granary::testing {

class InProcessServer {
public:
    static constexpr const char* kToken = "in-process-token";

    InProcessServer(const std::string& db_path, server::ApiConfig config = default_config(),
                    server::http::Limits limits = {})
        : api_(db_path, config), http_(install(api_, router_), limits) {
        port_ = http_.bind("127.0.0.1", 0);   // listening from here: requests queue until run() takes them
        thread_ = std::thread([this] { http_.run(); });
    }
    ~InProcessServer() {
        http_.stop();
        thread_.join();
    }

    static server::ApiConfig default_config() {
        server::ApiConfig c;
        c.token = kToken;
        c.queue.retry_backoff_s = 0;
        return c;
    }
    int port() const { return port_; }
    std::string url() const { return "http://127.0.0.1:" + std::to_string(port_); }
    httplib::Client reader() const { return loopback_client(port_); }
    httplib::Client writer() const { return loopback_client(port_, kToken); }
    server::HttpApi& api() { return api_; }

private:
    static const server::http::Router& install(server::HttpApi& api, server::http::Router& router) {
        api.install(router);
        return router;
    }

    server::HttpApi api_;
    server::http::Router router_;
    server::http::Server http_;
    int port_ = 0;
    std::thread thread_;
};

}  // namespace granary::testing
