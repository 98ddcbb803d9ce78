#include "process/server_config.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "command_line.hpp"
#include "common/digest.hpp"
#include "common/json_fields.hpp"

namespace granary::server {

namespace {

void apply_config_file(const std::string& path, ServerConfig& c) {
    std::ifstream in(path);
    if (!in) throw cli::UsageError("--config: cannot read '" + path + "'");
    std::stringstream text;
    text << in.rdbuf();
    try {
        nlohmann::json j = parse_body(text.str());
        FieldReader r(j, "");
        if (auto v = r.optional_string("db")) c.db_path = *v;
        if (auto v = r.optional_string("host")) c.host = *v;
        if (auto v = r.optional_integer("port")) c.port = static_cast<int>(*v);
        if (auto v = r.optional_string("token")) c.api.token = *v;
        if (auto v = r.optional_boolean("protect_reads")) c.api.protect_reads = *v;
        if (auto v = r.optional_integer("max_lost_attempts")) c.api.queue.max_lost_attempts = static_cast<int>(*v);
        if (auto v = r.optional_number("max_particle_steps")) c.api.max_particle_steps = *v;
        if (auto v = r.optional_integer("threads")) c.threads = static_cast<int>(*v);
        if (auto v = r.optional_number("lease_s")) c.api.queue.lease_s = *v;
        if (auto v = r.optional_integer("max_failures")) c.api.queue.max_failures = static_cast<int>(*v);
        if (auto v = r.optional_number("retry_backoff_s")) c.api.queue.retry_backoff_s = *v;
        if (auto v = r.optional_integer("max_study_bytes")) c.api.max_study_bytes = static_cast<std::size_t>(*v);
        if (auto v = r.optional_integer("max_body_bytes")) c.api.max_body_bytes = static_cast<std::size_t>(*v);
        // A mesh is a request body: unless set on its own, its limit follows a smaller body limit.
        if (auto v = r.optional_integer("max_mesh_bytes"))
            c.api.meshes.max_mesh_bytes = static_cast<std::size_t>(*v);
        else
            c.api.meshes.max_mesh_bytes = std::min(c.api.meshes.max_mesh_bytes, c.api.max_body_bytes);
        // A VTK series is a request body too (POST /api/worker/vtk): likewise.
        if (auto v = r.optional_integer("max_vtk_bytes"))
            c.api.max_vtk_bytes = static_cast<std::uint64_t>(*v);
        else
            c.api.max_vtk_bytes = std::min<std::uint64_t>(c.api.max_vtk_bytes, c.api.max_body_bytes);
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
        throw cli::UsageError("--config " + path + ": " + e.field + ": " + e.reason);
    }
}

void check(bool ok, const std::string& what) {
    if (!ok) throw cli::UsageError(what);
}

}  // namespace

ServerConfig load_server_config(const std::vector<std::string>& args) {
    CLI::App app("Serves the Granary queue and results over HTTP (API: server/API.md).");
    cli::apply_conventions(app, "granary-server");
    ServerConfig flags;   // the command line's values; a flag given wins over the file and the environment
    std::string config_file;
    auto* db = app.add_option("--db", flags.db_path, "database file (default granary.db; created if missing)")
                   ->type_name("PATH");
    auto* host = app.add_option("--host", flags.host,
                                "address to bind (default 127.0.0.1; other hosts then need the token to read)")
                     ->type_name("ADDR");
    auto* port = cli::add_integer(app, "--port", flags.port, 0, 65535, "port (0 picks a free one)");
    app.add_option("--port-file", flags.port_file, "write the bound port here once listening")->type_name("PATH");
    app.add_option("--config", config_file,
                   "JSON settings: db, host, port, token, protect_reads, threads, lease_s, max_failures,\n"
                   "max_lost_attempts, retry_backoff_s, max_particle_steps, max_study_bytes, max_body_bytes,\n"
                   "max_mesh_bytes, max_vtk_bytes, and the connection limits (server/API.md, Limits): header_timeout_s,\n"
                   "body_timeout_s, write_timeout_s, keep_alive_idle_s, max_keep_alive_requests,\n"
                   "max_request_line_bytes, max_header_bytes, max_header_count, max_connections,\n"
                   "max_connections_per_client, worker_threads, max_queued_requests")
        ->type_name("FILE");
    auto* token = app.add_option("--token", flags.api.token,
                                 "bearer token for writes (default $GRANARY_TOKEN; else one is generated)")
                      ->type_name("TOKEN");
    auto* lease = cli::add_number(app, "--lease", flags.api.queue.lease_s, 1, 86400,
                                  "seconds a claim lives without a heartbeat");
    auto* max_failures = cli::add_integer(app, "--max-failures", flags.api.queue.max_failures, 1, 1000,
                                          "failed attempts before a job is failed for good");
    auto* protect_reads = app.add_flag("--protect-reads", flags.api.protect_reads,
                                       "reads need the token from loopback too (behind a reverse proxy)");
    auto* max_lost = cli::add_integer(app, "--max-lost-attempts", flags.api.queue.max_lost_attempts, 1, 1000,
                                      "attempts whose worker vanished (lease expired) before a job is failed;\n"
                                      "they do not count as failures");
    auto* max_cost = cli::add_number(app, "--max-particle-steps", flags.api.max_particle_steps, 0, 1e30,
                                     "refuse a case estimated above this many particle-steps (0: no limit)");
    auto* backoff = cli::add_number(app, "--retry-backoff", flags.api.queue.retry_backoff_s, 0, 86400,
                                    "seconds before the first retry of a failed job, doubling");
    auto* threads = cli::add_integer(app, "--threads", flags.threads, 1, 256, "request threads for user routes (worker routes have their own)");
    cli::parse(app, args);

    ServerConfig c;
    if (!config_file.empty()) apply_config_file(config_file, c);
    if (auto t = cli::env("GRANARY_TOKEN")) c.api.token = *t;
    if (db->count()) c.db_path = flags.db_path;
    if (host->count()) c.host = flags.host;
    if (port->count()) c.port = flags.port;
    c.port_file = flags.port_file;
    if (token->count()) c.api.token = flags.api.token;
    if (lease->count()) c.api.queue.lease_s = flags.api.queue.lease_s;
    if (max_failures->count()) c.api.queue.max_failures = flags.api.queue.max_failures;
    if (protect_reads->count()) c.api.protect_reads = true;
    if (max_lost->count()) c.api.queue.max_lost_attempts = flags.api.queue.max_lost_attempts;
    if (max_cost->count()) c.api.max_particle_steps = flags.api.max_particle_steps;
    if (backoff->count()) c.api.queue.retry_backoff_s = flags.api.queue.retry_backoff_s;
    if (threads->count()) c.threads = flags.threads;

    check(c.port >= 0 && c.port <= 65535, "port must be 0-65535");
    check(c.threads >= 1 && c.threads <= 256, "threads must be 1-256");
    check(c.api.queue.lease_s >= 1, "lease must be at least 1 s");
    check(c.api.queue.max_failures >= 1, "max_failures must be at least 1");
    check(c.api.queue.max_lost_attempts >= 1 && c.api.queue.max_lost_attempts <= 1000,
          "max_lost_attempts must be 1-1000");
    check(std::isfinite(c.api.max_particle_steps) && c.api.max_particle_steps >= 0,
          "max_particle_steps must be a finite number >= 0 (0: no limit)");
    check(c.api.queue.retry_backoff_s >= 0, "retry_backoff_s must not be negative");
    check(c.api.max_study_bytes >= 1024 && c.api.max_body_bytes >= c.api.max_study_bytes,
          "need 1024 <= max_study_bytes <= max_body_bytes");
    check(c.api.meshes.max_mesh_bytes >= 84 && c.api.meshes.max_mesh_bytes <= c.api.max_body_bytes,
          "need 84 <= max_mesh_bytes <= max_body_bytes");
    check(c.api.max_vtk_bytes <= c.api.max_body_bytes, "need 0 <= max_vtk_bytes <= max_body_bytes");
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
