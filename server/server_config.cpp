#include "server_config.hpp"

#include <cmath>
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
           "  --config FILE         JSON settings: db, host, port, token, protect_reads, threads, lease_s,\n"
           "                        max_failures, max_lost_attempts, retry_backoff_s, max_particle_steps,\n"
           "                        max_study_bytes, max_body_bytes\n"
           "  --token TOKEN         bearer token for writes (default $GRANARY_TOKEN; else one is generated)\n"
           "  --protect-reads       reads need the token from loopback too (behind a reverse proxy)\n"
           "  --lease S             seconds a claim lives without a heartbeat (default 30)\n"
           "  --max-failures N      failed attempts before a job is failed for good (default 3)\n"
           "  --max-lost-attempts N attempts whose worker vanished (lease expired) before a job is failed\n"
           "                        (default 10; they do not count as failures)\n"
           "  --max-particle-steps X  refuse a case estimated above X particle-steps (default 1e13; 0: none)\n"
           "  --retry-backoff S     delay before the first retry of a failed job (default 5, doubling)\n"
           "  --threads N           request threads (default 8)\n";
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
        if (auto v = r.optional_boolean("protect_reads")) c.api.protect_reads = *v;
        if (auto v = r.optional_integer("max_lost_attempts")) c.api.queue.max_lost_attempts = static_cast<int>(*v);
        if (auto v = r.optional_number("max_particle_steps")) c.api.max_particle_steps = *v;
        if (auto v = r.optional_integer("threads")) c.threads = static_cast<int>(*v);
        if (auto v = r.optional_number("lease_s")) c.api.queue.lease_s = *v;
        if (auto v = r.optional_integer("max_failures")) c.api.queue.max_failures = static_cast<int>(*v);
        if (auto v = r.optional_number("retry_backoff_s")) c.api.queue.retry_backoff_s = *v;
        if (auto v = r.optional_integer("max_study_bytes")) c.api.max_study_bytes = static_cast<std::size_t>(*v);
        if (auto v = r.optional_integer("max_body_bytes")) c.api.max_body_bytes = static_cast<std::size_t>(*v);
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
                 "threads", "max-lost-attempts", "max-particle-steps"},
                {"help", "protect-reads"});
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
    c.api.queue.max_lost_attempts =
        static_cast<int>(cli.integer("max-lost-attempts", c.api.queue.max_lost_attempts, 1, 1000));
    c.api.max_particle_steps = cli.number("max-particle-steps", c.api.max_particle_steps, 0, 1e30);
    if (cli.flag("protect-reads")) c.api.protect_reads = true;
    c.threads = static_cast<int>(cli.integer("threads", c.threads, 1, 256));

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
    if (c.api.token.empty()) {
        c.api.token = random_hex(16);
        c.token_generated = true;
    } else {
        check(c.api.token.size() >= 8, "the token must be at least 8 characters");
    }
    return c;
}

}  // namespace granary::server
