#pragma once
// granary-server settings: defaults, then the --config JSON file, then the environment
// (GRANARY_TOKEN), then command-line flags. Loopback-only unless --host says otherwise.
#include <string>
#include <vector>

#include "http/limits.hpp"
#include "api/http_api.hpp"

namespace granary::server {

struct ServerConfig {
    std::string db_path = "granary.db";
    std::string host = "127.0.0.1";
    int port = 8080;                    // 0: any free port (see port_file)
    std::string port_file;              // written with the bound port once listening
    int threads = 8;                    // request threads for user routes (worker routes have http.worker_threads)
    bool token_generated = false;       // no token was configured: one was made for this run
    ApiConfig api;
    http::Limits http;                  // the connection layer's deadlines and bounds (server/API.md, "Limits")
};

// args without the program name. Throws cli::UsageError naming the offending option or config
// field, cli::InfoRequested for --help and --version.
ServerConfig load_server_config(const std::vector<std::string>& args);

}  // namespace granary::server
