#include "run_command.hpp"

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "backend.hpp"
#include "common/digest.hpp"
#include "common/errors.hpp"
#include "exit_codes.hpp"
#include "jobs/local_job_source.hpp"
#include "catalog/mesh_files.hpp"
#include "printing.hpp"
#include "catalog/results_report.hpp"
#include "process/stop_signals.hpp"
#include "store/store.hpp"
#include "catalog/study_catalog.hpp"

namespace granary::client {

namespace fs = std::filesystem;
using nlohmann::json;

void add_run_options(CLI::App& run, RunCommandLine& r) {
    run.description(
        "Runs a study on this machine: local database, in-process worker, no server.\n"
        "Running the same file again against the same --db resumes it (finished jobs are kept);\n"
        "--fresh submits it as a new study instead. Ctrl-C checkpoints the running job.\n"
        "Mesh files the study names by path (relative to FILE, optionally {\"path\", \"unit\": \"mm\"}) are\n"
        "stored in the database by SHA-256 and run by hash.");
    run.add_option("FILE", r.file, "the study file (schema/study-format.md)")->required()->type_name("");
    run.add_option("--db", r.db, "database file (default granary.db)")->type_name("PATH");
    run.add_option("--out", r.out_dir,
                   "where results go (default results): results.json, results.csv, segregation.csv,\n"
                   "plots/{discharge,segregation,flowrate}.{svg,csv}, timeseries/, vtk/CASE_rN/run.pvd\n"
                   "(cases with run.vtk_interval_s > 0; open in ParaView)")
        ->type_name("DIR");
    run.add_flag("--fresh", r.fresh, "submit the file as a new study instead of resuming");
    cli::add_number(run, "--checkpoint-every", r.options.checkpoint_every_s, 0.01, 86400,
                    "wall seconds between checkpoints");
    cli::add_number(run, "--lease", r.queue.lease_s, 1, 86400, "lease of the in-process worker");
    cli::add_number(run, "--max-particle-steps", r.policy.max_particle_steps, 0, 1e30,
                    "refuse a case estimated above this many particle-steps, particles x steps its time\n"
                    "limits allow (as granary-server; 0: no limit)");
}

namespace {

void write_file(const fs::path& path, const std::string& content) {
    fs::create_directories(path.parent_path());
    fs::path tmp = path;
    tmp += ".tmp";
    {
        std::ofstream out(tmp, std::ios::binary);
        out << content;
        if (!out) throw std::runtime_error("cannot write " + tmp.string());
    }
    fs::rename(tmp, path);
}

}  // namespace

std::string read_file(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in || std::filesystem::is_directory(path)) throw cli::UsageError("cannot read '" + path + "'");
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

void write_outputs(Backend& backend, long long study_id, const std::string& out_dir) {
    fs::path out(out_dir);
    json study = backend.study(study_id);
    json jobs = json::array();
    for (const auto& j : study["jobs"]) jobs.push_back(backend.job(j["id"].get<long long>()));
    write_file(out / "results.json",
               json{{"study", study}, {"results", backend.results(study_id)}, {"jobs", jobs}}.dump(2) + "\n");
    write_file(out / "results.csv", backend.results_csv(study_id, "cases"));
    write_file(out / "segregation.csv", backend.results_csv(study_id, "segregation"));
    for (const auto& name : server::ResultsReport::plot_names()) {
        write_file(out / "plots" / (name + ".svg"), backend.plot(study_id, name, "svg"));
        write_file(out / "plots" / (name + ".csv"), backend.plot(study_id, name, "csv"));   // to restyle it
    }
    for (const auto& j : study["jobs"]) {
        if (j["state"] != "done") continue;
        std::string file = j["case"].get<std::string>() + "_r" + std::to_string(j["replicate"].get<int>()) + ".csv";
        write_file(out / "timeseries" / file, backend.timeseries_csv(j["id"].get<long long>()));
    }
}

int run_command(const RunCommandLine& r, const server::CaseRunner& runner) {
    const std::string& file = r.file;
    const std::string& db = r.db;
    const std::string& out_dir = r.out_dir;
    const server::QueueConfig queue = r.queue;
    server::WorkerOptions options = r.options;
    // Mesh files the study names by local path go into the database; the study names them by hash.
    const server::LocalStudy local = server::resolve_mesh_files(read_file(file), fs::path(file).parent_path());
    const std::string& text = local.text;
    const server::SubmitPolicy& policy = r.policy;

    std::atomic<bool> stop{false};
    server::StopSignals signals([&] {
        std::fprintf(stderr, "granary: stopping; checkpointing the running job (Ctrl-C again to quit at once)\n");
        stop = true;
    });

    std::int64_t study_id = 0;
    {
        server::Store store(db);
        for (const server::MeshContent& mesh : local.meshes)
            store.write([&] { server::MeshCatalog(store).insert(mesh); });
        std::optional<std::string> key;
        // The same file against the same database is the same study: re-running resumes it.
        if (!r.fresh) key = "granary-run:" + server::sha256_hex(text);
        json submitted = server::StudyCatalog(store).submit(
            {text, fs::path(file).filename().string(), key}, policy);
        study_id = submitted["id"].get<std::int64_t>();
        std::fprintf(stderr, "granary: study %lld (%s), %d jobs, %s%s\n", static_cast<long long>(study_id),
                     submitted["name"].get<std::string>().c_str(), submitted["jobs_total"].get<int>(),
                     submitted["created"].get<bool>() ? "new" : "resumed: ",
                     submitted["created"].get<bool>() ? "" : (std::to_string(submitted["counts"]["done"].get<int>()) + " already done").c_str());
    }

    server::LocalJobSource source(db, queue, study_id);
    options.checkpoint_dir = server::checkpoint_dir_for(db);
    options.snapshot_dir = (fs::path(out_dir) / "vtk").string();
    options.progress_log_every_s = 15;
    options.idle_poll_s = 0.5;
    options.exit_when_drained = true;   // the source only serves this study
    options.log = [](const std::string& line) { std::fprintf(stderr, "granary: %s\n", line.c_str()); };
    server::WorkerIdentity who{server::make_worker_id(), server::host_name(), server::engine_version()};
    server::Worker worker(source, runner, who, options, stop);
    worker.run();

    auto backend = local_backend(db);
    json study = backend->study(study_id);
    if (stop.load() && (study["counts"]["queued"].get<int>() > 0 || study["counts"]["running"].get<int>() > 0)) {
        std::fprintf(stderr, "granary: interrupted; run the same command again to resume study %lld\n",
                     static_cast<long long>(study_id));
        return exit_code::interrupted;
    }
    std::printf("%s", format_results(backend->results(study_id)).c_str());
    std::fflush(stdout);   // the table before the log lines that follow on stderr
    write_outputs(*backend, study_id, out_dir);
    std::fprintf(stderr, "granary: wrote %s/results.json, results.csv, segregation.csv, plots/*.{svg,csv}, timeseries/\n",
                 out_dir.c_str());
    int unfinished = study["counts"]["failed"].get<int>() + study["counts"]["cancelled"].get<int>();
    if (unfinished > 0) {
        for (const auto& j : study["jobs"])
            if (j["state"] == "failed" || j["state"] == "cancelled")
                std::fprintf(stderr, "granary: job %lld (%s r%d) %s: %s\n", j["id"].get<long long>(),
                             j["case"].get<std::string>().c_str(), j["replicate"].get<int>(),
                             j["state"].get<std::string>().c_str(),
                             j["error"].is_string() ? j["error"].get<std::string>().c_str() : "");
        std::fprintf(stderr, "granary: %d job(s) did not finish; 'granary retry --db %s --study %lld' re-queues them\n",
                     unfinished, db.c_str(), static_cast<long long>(study_id));
        return exit_code::jobs_failed;
    }
    return exit_code::ok;
}

}  // namespace granary::client
