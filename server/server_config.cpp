#include "server_config.hpp"

#include <fstream>
#include <sstream>

#include "cli_args.hpp"
#include "digest.hpp"
#include "json_fields.hpp"

namespace granary::server {

std::string server_usage() {
    return "usage: granary-server [options]\n"
           "Serves the Granary queue and results over HTTP (API: server/API.md).\n"
           "  --db PATH             database file (default granary.db; created if missing)\n"
           "  --host ADDR           address to bind (default 127.0.0.1; other hosts then need the token to read)\n"
           "  --port N              port (default 8080; 0 picks a free one)\n"
           "  --port-file PATH      write the bound port here once listening\n"
           "  --config FILE         JSON settings: db, host, port, token, threads, lease_s, max_failures,\n"
           "                        retry_backoff_s, max_study_bytes, max_body_bytes, and the connection\n"
           "                        limits (server/API.md, Limits): header_timeout_s, body_timeout_s,\n"
           "                        write_timeout_s, keep_alive_idle_s, max_keep_alive_requests,\n"
           "                        max_request_line_bytes, max_header_bytes, max_header_count,\n"
           "                        max_connections, max_connections_per_client, worker_threads,\n"
           "                        max_queued_requests\n"
           "  --token TOKEN         bearer token for writes (default $GRANARY_TOKEN; else one is generated)\n"
           "  --lease S             seconds a claim lives without a heartbeat (default 30)\n"
           "  --max-failures N      failed attempts before a job is failed for good (default 3)\n"
           "  --retry-backoff S     delay before the first retry of a failed job (default 5, doubling)\n"
           "  --threads N           request threads for user routes (default 8; worker routes have their own)\n";
}

namespace {

void apply_config_file(const std::string& path, ServerConfig& c) {
    std::ifstream in(path);
    if (!in) throw UsageError("--config: cannot read '" + path + "'");
    std::stringstream text;
    text << in.rdbuf();
    try {
        nlohmann::json j = parse_body(text.str());
        FieldReader r(j, "");
        if (auto v = r.optional_string("db")) c.db_path = *v;
        if (auto v = r.optional_string("host")) c.host = *v;
        if (auto v = r.optional_integer("port")) c.port = static_cast<int>(*v);
        if (auto v = r.optional_string("token")) c.api.token = *v;
        if (auto v = r.optional_integer("threads")) c.threads = static_cast<int>(*v);
        if (auto v = r.optional_number("lease_s")) c.api.queue.lease_s = *v;
        if (auto v = r.optional_integer("max_failures")) c.api.queue.max_failures = static_cast<int>(*v);
        if (auto v = r.optional_number("retry_backoff_s")) c.api.queue.retry_backoff_s = *v;
        if (auto v = r.optional_integer("max_study_bytes")) c.api.max_study_bytes = static_cast<std::size_t>(*v);
        if (auto v = r.optional_integer("max_body_bytes")) c.api.max_body_bytes = static_cast<std::size_t>(*v);
        http::Limits& h = c.http;
        if (auto v = r.optional_number("header_timeout_s")) h.header_timeout_s = *v;
        if (auto v = r.optional_number("body_timeout_s")) h.body_timeout_s = *v;
        if (auto v = r.optional_number("write_timeout_s")) h.write_timeout_s = *v;
        if (auto v = r.optional_number("keep_alive_idle_s")) h.keep_alive_idle_s = *v;
        if (auto v = r.optional_integer("max_keep_alive_requests")) h.max_keep_alive_requests = static_cast<int>(*v);
        if (auto v = r.optional_integer("max_request_line_bytes")) h.max_request_line_bytes = static_cast<std::size_t>(*v);
        if (auto v = r.optional_integer("max_header_bytes")) h.max_header_bytes = static_cast<std::size_t>(*v);
        if (auto v = r.optional_integer("max_header_count")) h.max_header_count = static_cast<std::size_t>(*v);
        if (auto v = r.optional_integer("max_connections")) h.max_connections = static_cast<int>(*v);
        if (auto v = r.optional_integer("max_connections_per_client")) h.max_connections_per_client = static_cast<int>(*v);
        if (auto v = r.optional_integer("worker_threads")) h.worker_threads = static_cast<int>(*v);
        if (auto v = r.optional_integer("max_queued_requests")) h.max_queued_requests = static_cast<int>(*v);
        r.finish();
    } catch (const ServiceError& e) {
        throw UsageError("--config " + path + ": " + e.field + ": " + e.reason);
    }
}

void check(bool ok, const std::string& what) {
    if (!ok) throw UsageError(what);
}

}  // namespace

ServerConfig load_server_config(const std::vector<std::string>& args) {
    CliArgs cli(args,
                {"db", "host", "port", "port-file", "config", "token", "lease", "max-failures", "retry-backoff",
                 "threads"},
                {"help"});
    if (cli.flag("help")) throw UsageError("");
    if (!cli.positionals().empty()) throw UsageError("unexpected argument '" + cli.positionals().front() + "'");
    ServerConfig c;
    if (auto path = cli.value("config")) apply_config_file(*path, c);
    if (auto token = env("GRANARY_TOKEN")) c.api.token = *token;
    c.db_path = cli.value_or("db", c.db_path);
    c.host = cli.value_or("host", c.host);
    c.port = static_cast<int>(cli.integer("port", c.port, 0, 65535));
    c.port_file = cli.value_or("port-file", "");
    c.api.token = cli.value_or("token", c.api.token);
    c.api.queue.lease_s = cli.number("lease", c.api.queue.lease_s, 1, 86400);
    c.api.queue.max_failures = static_cast<int>(cli.integer("max-failures", c.api.queue.max_failures, 1, 1000));
    c.api.queue.retry_backoff_s = cli.number("retry-backoff", c.api.queue.retry_backoff_s, 0, 86400);
    c.threads = static_cast<int>(cli.integer("threads", c.threads, 1, 256));

    check(c.port >= 0 && c.port <= 65535, "port must be 0-65535");
    check(c.threads >= 1 && c.threads <= 256, "threads must be 1-256");
    check(c.api.queue.lease_s >= 1, "lease must be at least 1 s");
    check(c.api.queue.max_failures >= 1, "max_failures must be at least 1");
    check(c.api.queue.retry_backoff_s >= 0, "retry_backoff_s must not be negative");
    check(c.api.max_study_bytes >= 1024 && c.api.max_body_bytes >= c.api.max_study_bytes,
          "need 1024 <= max_study_bytes <= max_body_bytes");
    const http::Limits& h = c.http;
    auto seconds_ok = [](double s) { return s > 0 && s <= 3600; };
    check(seconds_ok(h.header_timeout_s), "header_timeout_s must be in (0, 3600]");
    check(seconds_ok(h.body_timeout_s), "body_timeout_s must be in (0, 3600]");
    check(seconds_ok(h.write_timeout_s), "write_timeout_s must be in (0, 3600]");
    check(seconds_ok(h.keep_alive_idle_s), "keep_alive_idle_s must be in (0, 3600]");
    check(h.max_keep_alive_requests >= 1, "max_keep_alive_requests must be at least 1");
    check(h.max_request_line_bytes >= 256 && h.max_request_line_bytes <= (1 << 20),
          "max_request_line_bytes must be 256-1048576");
    check(h.max_header_bytes >= 1024 && h.max_header_bytes <= (16 << 20), "max_header_bytes must be 1024-16777216");
    check(h.max_header_count >= 8 && h.max_header_count <= 100000, "max_header_count must be 8-100000");
    check(h.max_connections >= 1 && h.max_connections <= 100000, "max_connections must be 1-100000");
    check(h.max_connections_per_client >= 1 && h.max_connections_per_client <= h.max_connections,
          "max_connections_per_client must be 1-max_connections");
    check(h.worker_threads >= 1 && h.worker_threads <= 256, "worker_threads must be 1-256");
    check(h.max_queued_requests >= 1 && h.max_queued_requests <= 100000, "max_queued_requests must be 1-100000");
    if (c.api.token.empty()) {
        c.api.token = random_hex(16);
        c.token_generated = true;
    } else {
        check(c.api.token.size() >= 8, "the token must be at least 8 characters");
    }
    return c;
}

}  // namespace granary::server
