#pragma once
// What one client may cost the connection layer: time, bytes and connections. Every limit is
// enforced while a request is read, so a request over it is never buffered whole.
#include <cstddef>

namespace granary::server::http {

struct Limits {
    double header_timeout_s = 10;            // from connect (or a keep-alive request's first byte) to the end of its headers
    double body_timeout_s = 60;              // from the end of the headers to the end of the body
    double write_timeout_s = 60;             // to write a whole response
    double keep_alive_idle_s = 5;            // an idle keep-alive connection is closed after this
    int max_keep_alive_requests = 100;       // then the response says "Connection: close"
    std::size_t max_request_line_bytes = 8 << 10;   // 414 beyond
    std::size_t max_header_bytes = 32 << 10;        // the whole header section; 431 beyond
    std::size_t max_header_count = 100;             // 431 beyond
    int max_connections = 1024;              // open at once, all clients; more are answered 503 and closed
    int max_connections_per_client = 128;    // open at once from one address
    int worker_threads = 4;                  // handler threads for /api/worker/* only
    int user_threads = 8;                    // handler threads for every other route
    int max_queued_requests = 256;           // complete requests waiting for a handler thread, per pool; 503 beyond
};

}  // namespace granary::server::http
