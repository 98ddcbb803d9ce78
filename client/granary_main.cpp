// granary: the command-line client. Talks to a granary-server (--server, $GRANARY_SERVER) or,
// with --db, straight to a local database file; "granary run" needs neither.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "backend.hpp"
#include "cli_args.hpp"
#include "diagnose_command.hpp"
#include "digest.hpp"
#include "errors.hpp"
#include "exit_codes.hpp"
#include "mesh_files.hpp"
#include "printing.hpp"
#include "run_command.hpp"
#include "silo/silo_run.hpp"
#include "worker_cli.hpp"

namespace {

using namespace granary;
using namespace granary::client;
using nlohmann::json;
using server::CliArgs;
using server::UsageError;

const char* const kUsage =
    "usage: granary COMMAND [options]\n"
    "  run FILE [--db PATH] [--out DIR]   run a study here: local database, no server (see granary run --help)\n"
    "  submit FILE [--key KEY]            submit a study file to the server (uploading the mesh files it\n"
    "                                     names); prints its id and jobs\n"
    "  status [ID]                        all studies, or one study with its jobs, progress and ETA\n"
    "  job ID                             one job: state, attempts, progress, error, provenance\n"
    "  results ID [--csv] [--segregation] a study's results per case (table, or CSV)\n"
    "  cancel ID [--study]                cancel a job (or with --study, every unfinished job of study ID)\n"
    "  retry ID [--study]                 re-queue a failed or cancelled job (or all of study ID's)\n"
    "  worker [options]                   run a worker (see granary worker --help)\n"
    "  measured upload ID FILE            upload measured data (.csv or .json) for study ID\n"
    "  measured show ID                   the study's current measured data\n"
    "  diagnose ID [--candidates a,b] [--held-out c,d] [--options FILE] [--wait]\n"
    "                                     diagnose study ID against its measured data; --wait prints\n"
    "                                     progress, then the report (with --db: runs it here, always waits)\n"
    "  diagnosis ID [--cancel]            one diagnosis: status, progress, verdict (the report once done)\n"
    "  diagnoses ID                       the diagnoses of study ID\n"
    "common options:\n"
    "  --server URL   granary-server to talk to (default $GRANARY_SERVER, else http://127.0.0.1:8080)\n"
    "  --token TOKEN  bearer token for writes (default $GRANARY_TOKEN)\n"
    "  --db PATH      use this database file directly instead of a server\n"
    "  --json         print the API's JSON instead of a table\n"
    "exit codes: 0 ok, 1 error, 2 usage, 3 refused (bad input, wrong state, bad token), 4 not found,\n"
    "            5 server unreachable, 6 some jobs failed (run) or the diagnosis failed or was cancelled,\n"
    "            130 interrupted\n";

long long parse_id(const std::string& text, const char* what) {
    try {
        std::size_t used = 0;
        long long id = std::stoll(text, &used);
        if (used == text.size() && id > 0) return id;
    } catch (const std::exception&) {
    }
    throw UsageError(std::string(what) + " must be a positive integer, not '" + text + "'");
}

// may_create: submitting to --db creates the file; reading a missing one is a typo.
std::unique_ptr<Backend> connect(const CliArgs& cli, bool may_create = false) {
    if (auto db = cli.value("db")) {
        if (cli.value("server")) throw UsageError("give either --db or --server, not both");
        if (!may_create && !std::filesystem::exists(*db)) throw UsageError("no database file '" + *db + "'");
        return local_backend(*db);
    }
    std::string url = cli.value("server").value_or(server::env("GRANARY_SERVER").value_or("http://127.0.0.1:8080"));
    std::string token = cli.value("token").value_or(server::env("GRANARY_TOKEN").value_or(""));
    return http_backend(url, token);
}

int print(const CliArgs& cli, const json& j, const std::string& table) {
    std::printf("%s", cli.flag("json") ? (j.dump(2) + "\n").c_str() : table.c_str());
    return exit_code::ok;
}

int dispatch(const std::string& command, const std::vector<std::string>& args) {
    const server::CaseRunner engine = [](const silo::SiloCase& c, const silo::RunHooks& h) {
        return silo::run_silo_case(c, h);
    };
    if (command == "run") return run_command(args, engine);
    if (command == "worker") return server::run_worker_cli("granary worker", args, engine);
    CliArgs cli(args, {"server", "token", "db", "key", "candidates", "held-out", "options"},
                {"json", "csv", "segregation", "study", "wait", "cancel"});
    const auto& pos = cli.positionals();
    auto one_id = [&](const char* what) {
        if (pos.size() != 1) throw UsageError("granary " + command + " needs one " + what);
        return parse_id(pos[0], what);
    };
    if (command == "submit") {
        if (pos.size() != 1) throw UsageError("granary submit needs one study FILE");
        // Meshes the file names by local path are read here and uploaded; the study names them by hash.
        const server::LocalStudy study =
            server::resolve_mesh_files(read_file(pos[0]), std::filesystem::path(pos[0]).parent_path());
        // A fresh key per invocation: a retry after a lost reply cannot create the study twice.
        std::string key = cli.value("key").value_or("submit-" + server::random_hex(12));
        auto backend = connect(cli, true);
        for (const server::MeshContent& mesh : study.meshes) backend->upload_mesh(mesh.bytes);
        json out = backend->submit(study.text, std::filesystem::path(pos[0]).filename().string(), key);
        std::string note = out["created"].get<bool>() ? "submitted" : "already submitted with this key";
        return print(cli, out, note + ": " + format_study(out));
    }
    if (command == "status") {
        if (pos.size() > 1) throw UsageError("granary status takes at most one study ID");
        auto backend = connect(cli);
        if (pos.empty()) {
            json list = backend->studies();
            return print(cli, list, format_studies(list));
        }
        json s = backend->study(parse_id(pos[0], "study ID"));
        return print(cli, s, format_study(s));
    }
    if (command == "job") {
        auto id = one_id("job ID");
        json j = connect(cli)->job(id);
        return print(cli, j, format_job(j));
    }
    if (command == "results") {
        auto id = one_id("study ID");
        auto backend = connect(cli);
        if (cli.flag("csv") || cli.flag("segregation")) {
            std::printf("%s", backend->results_csv(id, cli.flag("segregation") ? "segregation" : "cases").c_str());
            return exit_code::ok;
        }
        json r = backend->results(id);
        return print(cli, r, format_results(r));
    }
    if (command == "cancel" || command == "retry") {
        bool study = cli.flag("study");
        auto id = one_id(study ? "study ID" : "job ID");
        auto backend = connect(cli);
        bool cancel = command == "cancel";
        if (study) {
            json out = cancel ? backend->cancel_study(id) : backend->retry_study(id);
            std::string line = std::string(cancel ? "cancelled " : "re-queued ") + std::to_string(out["changed"].get<int>()) +
                               " job(s)\n" + format_study(out["study"]);
            return print(cli, out, line);
        }
        json out = cancel ? backend->cancel_job(id) : backend->retry_job(id);
        return print(cli, out, "job " + std::to_string(id) + " is now " + out["state"].get<std::string>() + "\n");
    }
    if (command == "measured") {
        if (pos.size() == 3 && pos[0] == "upload") {
            const std::string ext = std::filesystem::path(pos[2]).extension().string();
            if (ext != ".csv" && ext != ".json") throw UsageError("measured data FILE must end in .csv or .json");
            auto id = parse_id(pos[1], "study ID");
            json out = connect(cli)->upload_measured(id, read_file(pos[2]), ext.substr(1),
                                                     std::filesystem::path(pos[2]).filename().string());
            return print(cli, out, "uploaded " + format_measured(out));
        }
        if (pos.size() == 2 && pos[0] == "show") {
            json out = connect(cli)->measured(parse_id(pos[1], "study ID"));
            return print(cli, out, format_measured(out));
        }
        throw UsageError("granary measured upload STUDY_ID FILE.csv|FILE.json, or granary measured show STUDY_ID");
    }
    if (command == "diagnose") {
        auto study_id = one_id("study ID");
        json options = cli.value("options") ? json::parse(read_file(*cli.value("options")), nullptr, false) : json::object();
        if (!options.is_object()) throw UsageError("--options FILE must hold a JSON object");
        auto list = [](const std::string& text) {
            json out = json::array();
            std::stringstream in(text);
            for (std::string item; std::getline(in, item, ',');)
                if (!item.empty()) out.push_back(item);
            return out;
        };
        if (auto v = cli.value("candidates")) options["candidates"] = list(*v);
        if (auto v = cli.value("held-out")) options["held_out_cases"] = list(*v);
        auto backend = connect(cli);
        const auto db = cli.value("db");
        // Here (--db) the same request again is the same diagnosis, so re-running resumes it.
        std::string key = cli.value("key").value_or(
            db ? "granary-diagnose:" + server::sha256_hex(std::to_string(study_id) + options.dump())
               : "diagnose-" + server::random_hex(12));
        json d = backend->diagnose(study_id, options, key);
        std::fprintf(stderr, "granary: diagnosis %lld of study %lld %s\n", d["id"].get<long long>(),
                     static_cast<long long>(study_id), d["created"].get<bool>() ? "queued" : "(already submitted)");
        if (db && !run_diagnosis_with_signals(*db, study_id, d["id"].get<std::int64_t>(), engine))
            return exit_code::interrupted;
        if (!db && !cli.flag("wait")) return print(cli, d, format_diagnosis(d));
        return finish_diagnosis(*backend, wait_for_diagnosis(*backend, d["id"].get<std::int64_t>()), cli.flag("json"));
    }
    if (command == "diagnosis") {
        auto id = one_id("diagnosis ID");
        auto backend = connect(cli);
        if (cli.flag("cancel")) {
            json out = backend->cancel_diagnosis(id);
            return print(cli, out, format_diagnosis(out));
        }
        json d = backend->diagnosis(id);
        if (cli.flag("json")) return print(cli, d, "");
        if (d["status"] == "done")   // the report opens with the verdict and summary
            std::printf("%s\n%s", format_diagnosis_progress(d).c_str(), backend->diagnosis_report_text(id).c_str());
        else
            std::printf("%s", format_diagnosis(d).c_str());
        return exit_code::ok;
    }
    if (command == "diagnoses") {
        json out = connect(cli)->diagnoses(one_id("study ID"));
        return print(cli, out, format_diagnoses(out));
    }
    throw UsageError("unknown command '" + command + "'");
}

}  // namespace

int main(int argc, char** argv) {
    auto args = server::to_args(argc, argv, 2);
    std::string command = argc >= 2 ? argv[1] : "";
    if (command.empty() || command == "--help" || command == "-h" || command == "help") {
        std::printf("%s", kUsage);
        return command.empty() ? exit_code::usage : exit_code::ok;
    }
    try {
        return dispatch(command, args);
    } catch (const UsageError& e) {
        std::fprintf(stderr, "granary: %s (see granary %s--help)\n", e.what(), command == "run" ? "run " : "");
        return exit_code::usage;
    } catch (const server::ServiceError& e) {
        std::fprintf(stderr, "granary: %s%s%s\n", e.field.c_str(), e.field.empty() ? "" : ": ", e.reason.c_str());
        return e.kind == server::ErrorKind::not_found ? exit_code::not_found : exit_code::rejected;
    } catch (const Unreachable& e) {
        std::fprintf(stderr, "granary: %s; is granary-server running? (--server or GRANARY_SERVER)\n", e.what());
        return exit_code::unreachable;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "granary: %s\n", e.what());
        return exit_code::failure;
    }
}
