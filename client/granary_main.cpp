// granary: the command-line client. Talks to a granary-server (--server, $GRANARY_SERVER) or,
// with --db, straight to a local database file; "granary run" needs neither.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "backend.hpp"
#include "command_line.hpp"
#include "diagnose_command.hpp"
#include "common/digest.hpp"
#include "common/errors.hpp"
#include "exit_codes.hpp"
#include "catalog/mesh_files.hpp"
#include "printing.hpp"
#include "run_command.hpp"
#include "silo/silo_run.hpp"
#include "process/worker_cli.hpp"

namespace {

using namespace granary;
using namespace granary::client;
using nlohmann::json;

const char* const kExitCodes =
    "exit codes: 0 ok, 1 error, 2 usage, 3 refused (bad input, wrong state, bad token), 4 not found,\n"
    "            5 server unreachable, 6 some jobs failed (run) or the diagnosis failed or was cancelled,\n"
    "            130 interrupted";

// Where a command's requests go: a granary-server, or a database file on this machine.
struct Connection {
    std::string server, token, db;
    bool json = false;
};

void add_connection_options(CLI::App& command, Connection& c) {
    auto* db = command.add_option("--db", c.db, "use this database file directly instead of a server")->type_name("PATH");
    command.add_option("--server", c.server, "granary-server to talk to (default $GRANARY_SERVER, else http://127.0.0.1:8080)")
        ->type_name("URL")
        ->excludes(db);
    command.add_option("--token", c.token, "bearer token for writes (default $GRANARY_TOKEN)")->type_name("TOKEN");
    command.add_flag("--json", c.json, "print the API's JSON instead of a table");
}

// may_create: submitting to --db creates the file; reading a missing one is a typo.
std::unique_ptr<Backend> connect(const Connection& c, bool may_create = false) {
    if (!c.db.empty()) {
        if (!may_create && !std::filesystem::exists(c.db)) throw cli::UsageError("no database file '" + c.db + "'");
        return local_backend(c.db);
    }
    std::string url = !c.server.empty() ? c.server : cli::env("GRANARY_SERVER").value_or("http://127.0.0.1:8080");
    std::string token = !c.token.empty() ? c.token : cli::env("GRANARY_TOKEN").value_or("");
    return http_backend(url, token);
}

int print(const Connection& c, const json& j, const std::string& table) {
    std::printf("%s", c.json ? (j.dump(2) + "\n").c_str() : table.c_str());
    return exit_code::ok;
}

// "a,b,,c" -> ["a", "b", "c"]
json comma_list(const std::string& text) {
    json out = json::array();
    std::stringstream in(text);
    for (std::string item; std::getline(in, item, ',');)
        if (!item.empty()) out.push_back(item);
    return out;
}

// A refusal as a user reads it. A bad request's field is the place in what they sent (a JSON
// pointer into the study file, a row of measured data, a header) and goes first; the other
// refusals name an identifier (study_id, job_id, state), which stays in the API's JSON for
// programs: their reason says it in words ("no study 99").
std::string describe(const server::ServiceError& e) {
    const bool field_is_a_place = e.kind == server::ErrorKind::bad_request || e.kind == server::ErrorKind::unauthorized ||
                                  e.kind == server::ErrorKind::payload_too_large;
    if (!field_is_a_place || e.field.empty()) return e.reason;
    return e.field + ": " + e.reason;
}

int run_client(int argc, char** argv) {
    const server::CaseRunner engine = [](const silo::SiloCase& c, const silo::RunHooks& h) {
        return silo::run_silo_case(c, h);
    };
    CLI::App app("granary: Granary's command-line client (DEM silo discharge studies).\n"
                 "Talks to a granary-server (--server, $GRANARY_SERVER) or, with --db, straight to a\n"
                 "database file; 'granary run' needs neither. 'granary COMMAND --help' for each command.");
    cli::apply_conventions(app, "granary");
    app.footer(kExitCodes);
    app.require_subcommand(1);

    Connection conn;
    long long id = 0;
    std::string file, key, candidates, held_out, options_file;
    bool csv = false, segregation = false, whole_study = false, wait = false, cancel = false;

    RunCommandLine run_line;
    auto* run = app.add_subcommand("run", "run a study here: local database, in-process worker, no server");
    add_run_options(*run, run_line);

    auto* submit = app.add_subcommand("submit", "submit a study file to the server (uploading the mesh files it names); prints its id and jobs");
    submit->add_option("FILE", file, "the study file")->required()->type_name("");
    submit->add_option("--key", key, "idempotency key: the same key and file never make two studies")->type_name("KEY");
    add_connection_options(*submit, conn);

    auto* status = app.add_subcommand("status", "all studies, or one study with its jobs, progress and ETA");
    cli::add_id(*status, id, "STUDY_ID", "the study (default: list every study)")->required(false);
    add_connection_options(*status, conn);

    auto* job = app.add_subcommand("job", "one job: state, attempts, progress, error, provenance");
    cli::add_id(*job, id, "JOB_ID", "the job");
    add_connection_options(*job, conn);

    auto* results = app.add_subcommand("results", "a study's results per case (table, or CSV)");
    cli::add_id(*results, id, "STUDY_ID", "the study");
    results->add_flag("--csv", csv, "the per-case table as CSV");
    results->add_flag("--segregation", segregation, "the segregation samples as CSV");
    add_connection_options(*results, conn);

    auto* cancel_command = app.add_subcommand("cancel", "cancel a job (or with --study, every unfinished job of a study)");
    auto* retry = app.add_subcommand("retry", "re-queue a failed or cancelled job (or with --study, all of a study's)");
    for (CLI::App* c : {cancel_command, retry}) {
        cli::add_id(*c, id, "ID", "the job, or with --study the study");
        c->add_flag("--study", whole_study, "ID is a study: every job of it");
        add_connection_options(*c, conn);
    }

    auto* worker = app.add_subcommand("worker", "run a worker (as granary-worker)");
    server::WorkerCommandLine worker_line;
    server::add_worker_options(*worker, worker_line);

    auto* measured = app.add_subcommand("measured", "measured lab data of a study");
    measured->require_subcommand(1);
    auto* upload = measured->add_subcommand("upload", "upload measured data (.csv or .json) for a study");
    cli::add_id(*upload, id, "STUDY_ID", "the study");
    upload->add_option("FILE", file, "the data, FILE.csv or FILE.json")->required()->type_name("");
    add_connection_options(*upload, conn);
    auto* show = measured->add_subcommand("show", "the study's current measured data");
    cli::add_id(*show, id, "STUDY_ID", "the study");
    add_connection_options(*show, conn);

    auto* diagnose = app.add_subcommand(
        "diagnose", "diagnose a study against its measured data; --wait prints progress, then the report\n"
                    "(with --db: runs it here, always waits)");
    cli::add_id(*diagnose, id, "STUDY_ID", "the study");
    diagnose->add_option("--candidates", candidates, "candidate effects to fit, comma-separated (default all)")
        ->type_name("A,B");
    diagnose->add_option("--held-out", held_out, "cases scored but not fitted, comma-separated")->type_name("C,D");
    diagnose->add_option("--options", options_file, "diagnosis options as a JSON object (server/API.md)")->type_name("FILE");
    diagnose->add_option("--key", key, "idempotency key")->type_name("KEY");
    diagnose->add_flag("--wait", wait, "wait for the diagnosis, printing progress, then print its report");
    add_connection_options(*diagnose, conn);

    auto* diagnosis = app.add_subcommand("diagnosis", "one diagnosis: status, progress, verdict (the report once done)");
    cli::add_id(*diagnosis, id, "DIAGNOSIS_ID", "the diagnosis");
    diagnosis->add_flag("--cancel", cancel, "cancel it");
    add_connection_options(*diagnosis, conn);

    auto* diagnoses = app.add_subcommand("diagnoses", "the diagnoses of a study");
    cli::add_id(*diagnoses, id, "STUDY_ID", "the study");
    add_connection_options(*diagnoses, conn);

    cli::parse(app, cli::to_args(argc, argv));

    if (*run) return run_command(run_line, engine);
    if (*worker) return server::run_worker("granary worker", worker_line, engine);
    if (*submit) {
        // Meshes the file names by local path are read here and uploaded; the study names them by hash.
        const server::LocalStudy study =
            server::resolve_mesh_files(read_file(file), std::filesystem::path(file).parent_path());
        // A fresh key per invocation: a retry after a lost reply cannot create the study twice.
        if (key.empty()) key = "submit-" + server::random_hex(12);
        auto backend = connect(conn, true);
        for (const server::MeshContent& mesh : study.meshes) backend->upload_mesh(mesh.bytes);
        json out = backend->submit(study.text, std::filesystem::path(file).filename().string(), key);
        std::string note = out["created"].get<bool>() ? "submitted" : "already submitted with this key";
        return print(conn, out, note + ": " + format_study(out));
    }
    if (*status) {
        auto backend = connect(conn);
        if (id == 0) {
            json list = backend->studies();
            return print(conn, list, format_studies(list));
        }
        json s = backend->study(id);
        return print(conn, s, format_study(s));
    }
    if (*job) {
        json j = connect(conn)->job(id);
        return print(conn, j, format_job(j));
    }
    if (*results) {
        auto backend = connect(conn);
        if (csv || segregation) {
            std::printf("%s", backend->results_csv(id, segregation ? "segregation" : "cases").c_str());
            return exit_code::ok;
        }
        json r = backend->results(id);
        return print(conn, r, format_results(r));
    }
    if (*cancel_command || *retry) {
        auto backend = connect(conn);
        const bool is_cancel = static_cast<bool>(*cancel_command);
        if (whole_study) {
            json out = is_cancel ? backend->cancel_study(id) : backend->retry_study(id);
            std::string line = std::string(is_cancel ? "cancelled " : "re-queued ") +
                               std::to_string(out["changed"].get<int>()) + " job(s)\n" + format_study(out["study"]);
            return print(conn, out, line);
        }
        json out = is_cancel ? backend->cancel_job(id) : backend->retry_job(id);
        return print(conn, out, "job " + std::to_string(id) + " is now " + out["state"].get<std::string>() + "\n");
    }
    if (*upload) {
        const std::string ext = std::filesystem::path(file).extension().string();
        if (ext != ".csv" && ext != ".json")
            throw cli::UsageError("FILE must end in .csv or .json, not '" + file + "'", "granary measured upload");
        json out = connect(conn)->upload_measured(id, read_file(file), ext.substr(1),
                                                  std::filesystem::path(file).filename().string());
        return print(conn, out, "uploaded " + format_measured(out));
    }
    if (*show) {
        json out = connect(conn)->measured(id);
        return print(conn, out, format_measured(out));
    }
    if (*diagnose) {
        json options = !options_file.empty() ? json::parse(read_file(options_file), nullptr, false) : json::object();
        if (!options.is_object()) throw cli::UsageError("--options: '" + options_file + "' must hold a JSON object", "granary diagnose");
        if (!candidates.empty()) options["candidates"] = comma_list(candidates);
        if (!held_out.empty()) options["held_out_cases"] = comma_list(held_out);
        auto backend = connect(conn);
        const bool here = !conn.db.empty();
        // Here (--db) the same request again is the same diagnosis, so re-running resumes it.
        if (key.empty())
            key = here ? "granary-diagnose:" + server::sha256_hex(std::to_string(id) + options.dump())
                       : "diagnose-" + server::random_hex(12);
        json d = backend->diagnose(id, options, key);
        std::fprintf(stderr, "granary: diagnosis %lld of study %lld %s\n", d["id"].get<long long>(), id,
                     d["created"].get<bool>() ? "queued" : "(already submitted)");
        if (here && !run_diagnosis_with_signals(conn.db, id, d["id"].get<std::int64_t>(), engine))
            return exit_code::interrupted;
        if (!here && !wait) return print(conn, d, format_diagnosis(d));
        return finish_diagnosis(*backend, wait_for_diagnosis(*backend, d["id"].get<std::int64_t>()), conn.json);
    }
    if (*diagnosis) {
        auto backend = connect(conn);
        if (cancel) {
            json out = backend->cancel_diagnosis(id);
            return print(conn, out, format_diagnosis(out));
        }
        json d = backend->diagnosis(id);
        if (conn.json) return print(conn, d, "");
        if (d["status"] == "done")   // the report opens with the verdict and summary
            std::printf("%s\n%s", format_diagnosis_progress(d).c_str(), backend->diagnosis_report_text(id).c_str());
        else
            std::printf("%s", format_diagnosis(d).c_str());
        return exit_code::ok;
    }
    if (*diagnoses) {
        json out = connect(conn)->diagnoses(id);
        return print(conn, out, format_diagnoses(out));
    }
    throw cli::UsageError("a command is needed", "granary");
}

}  // namespace

int main(int argc, char** argv) {
    try {
        return cli::run_guarded("granary", [&] { return run_client(argc, argv); });
    } catch (const server::ServiceError& e) {
        std::fprintf(stderr, "granary: %s\n", describe(e).c_str());
        return e.kind == server::ErrorKind::not_found ? exit_code::not_found : exit_code::rejected;
    } catch (const Unreachable& e) {
        std::fprintf(stderr, "granary: %s; is granary-server running? (--server or GRANARY_SERVER)\n", e.what());
        return exit_code::unreachable;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "granary: %s\n", e.what());
        return exit_code::failure;
    }
}
