#pragma once
// The HTTP API served from a thread of the test process, on a free loopback port.
#include <httplib.h>

#include <thread>

#include "http_api.hpp"
#include "test_env.hpp"

namespace granary::testing {

class InProcessServer {
public:
    static constexpr const char* kToken = "in-process-token";

    InProcessServer(const std::string& db_path, server::ApiConfig config = default_config())
        : api_(db_path, config) {
        api_.install(http_);
        port_ = http_.bind_to_any_port("127.0.0.1");
        if (port_ <= 0) throw std::runtime_error("cannot bind a loopback port");
        thread_ = std::thread([this] { http_.listen_after_bind(); });
        if (!wait_until([&] { return http_.is_running(); }, 10)) throw std::runtime_error("server did not start");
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
    server::HttpApi api_;
    httplib::Server http_;
    int port_ = 0;
    std::thread thread_;
};

}  // namespace granary::testing
