#include "printing.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <vector>

namespace granary::client {

using nlohmann::json;

namespace {

// Columns padded to their widest cell.
class Table {
public:
    explicit Table(std::vector<std::string> header) { rows_.push_back(std::move(header)); }
    void add(std::vector<std::string> row) { rows_.push_back(std::move(row)); }
    std::string str() const {
        std::vector<std::size_t> width;
        for (const auto& row : rows_)
            for (std::size_t i = 0; i < row.size(); ++i) {
                if (width.size() <= i) width.push_back(0);
                width[i] = std::max(width[i], display_width(row[i]));
            }
        std::string out;
        for (const auto& row : rows_) {
            std::string line;
            for (std::size_t i = 0; i < row.size(); ++i) {
                line += row[i];
                if (i + 1 < row.size()) line += std::string(width[i] - display_width(row[i]) + 2, ' ');
            }
            out += line + "\n";
        }
        return out;
    }

private:
    static std::size_t display_width(const std::string& s) {   // UTF-8 continuation bytes take no column
        std::size_t n = 0;
        for (unsigned char c : s) n += (c & 0xC0) != 0x80;
        return n;
    }
    std::vector<std::vector<std::string>> rows_;
};

std::string number(const json& v, int precision) {
    if (!v.is_number()) return "-";
    char buffer[48];
    std::snprintf(buffer, sizeof buffer, "%.*f", precision, v.get<double>());
    return buffer;
}

std::string general(const json& v) {
    if (!v.is_number()) return "-";
    char buffer[48];
    std::snprintf(buffer, sizeof buffer, "%g", v.get<double>());
    return buffer;
}

std::string text(const json& v) { return v.is_string() ? v.get<std::string>() : v.is_null() ? "-" : v.dump(); }

std::string percent(const json& v) {
    if (!v.is_number()) return "-";
    return number(v.get<double>() * 100, 0) + "%";
}

std::string eta(const json& v) { return v.is_number() ? format_duration(v.get<double>()) : "-"; }

std::string counts_line(const json& counts) {
    std::string out;
    for (const char* state : {"done", "running", "queued", "failed", "cancelled"})
        if (counts.value(state, 0) > 0) out += (out.empty() ? "" : ", ") + std::to_string(counts.value(state, 0)) + " " + state;
    return out.empty() ? "no jobs" : out;
}

std::string mean_spread(const json& stats, int precision) {
    if (!stats.is_object()) return "-";
    std::string out = number(stats["mean"], precision);
    if (stats["spread"].is_number()) out += " ± " + number(stats["spread"], precision);
    return out;
}

}  // namespace

std::string format_duration(double seconds) {
    if (!std::isfinite(seconds) || seconds < 0) return "-";
    long s = std::lround(seconds);
    char buffer[48];
    if (s < 90) std::snprintf(buffer, sizeof buffer, "%ld s", s);
    else if (s < 5400) std::snprintf(buffer, sizeof buffer, "%ld min %02ld s", s / 60, s % 60);
    else std::snprintf(buffer, sizeof buffer, "%ld h %02ld min", s / 3600, (s / 60) % 60);
    return buffer;
}

std::string format_studies(const json& list) {
    const json& studies = list["studies"];
    if (studies.empty()) return "no studies\n";
    Table t({"ID", "NAME", "STATE", "JOBS", "PROGRESS", "ETA", "SUBMITTED"});
    for (const auto& s : studies)
        t.add({std::to_string(s["id"].get<long long>()), text(s["name"]), text(s["state"]),
               std::to_string(s["counts"].value("done", 0)) + "/" + std::to_string(s["jobs_total"].get<int>()),
               percent(s["progress"]), eta(s["eta_s"]), text(s["submitted_at"])});
    return t.str();
}

std::string format_study(const json& s) {
    std::ostringstream out;
    out << "study " << s["id"].get<long long>() << " (" << text(s["name"]) << "): " << text(s["state"]) << ", "
        << counts_line(s["counts"]) << "; " << percent(s["progress"]) << " done";
    if (s["eta_s"].is_number() && s["state"] != "done") out << ", about " << eta(s["eta_s"]) << " left";
    out << "\n";
    if (!text(s["source_name"]).empty() && s["source_name"] != "") out << "file " << text(s["source_name"]) << ", ";
    out << "submitted " << text(s["submitted_at"]) << "\n\n";
    Table t({"JOB", "CASE", "REP", "STATE", "PHASE", "PROGRESS", "ETA", "ATTEMPTS", "ERROR"});
    for (const auto& j : s["jobs"]) {
        std::string error = text(j["error"]);
        if (error.size() > 60) error = error.substr(0, 57) + "...";
        t.add({std::to_string(j["id"].get<long long>()), text(j["case"]), std::to_string(j["replicate"].get<int>()),
               text(j["state"]), text(j["phase"]), percent(j["fraction_done"]), eta(j["eta_s"]),
               std::to_string(j["attempts"].get<int>()), error});
    }
    out << t.str();
    return out.str();
}

std::string format_job(const json& j) {
    std::ostringstream out;
    out << "job " << j["id"].get<long long>() << " of study " << j["study_id"].get<long long>() << ": case "
        << text(j["case"]) << " replicate " << j["replicate"].get<int>() << ", " << text(j["state"]) << "\n";
    if (j["progress"].is_object())
        out << "progress: " << text(j["progress"]["phase"]) << " " << percent(j["progress"]["fraction_done"])
            << ", simulated " << general(j["progress"]["simulated_time_s"]) << " s, eta "
            << eta(j["progress"]["eta_s"]) << "\n";
    if (j["error"].is_string()) out << "error (" << text(j["error_kind"]) << "): " << text(j["error"]) << "\n";
    const json& p = j["provenance"];
    out << "provenance: study file " << (p["study_file"] == "" ? "-" : text(p["study_file"])) << " (sha256 "
        << text(p["study_sha256"]).substr(0, 12) << "), engine " << text(p["engine_version"]) << ", seed "
        << text(p["seed"]) << ", threads " << text(p["threads"]) << ", host " << text(p["host"]) << ", "
        << text(p["started_at"]) << " .. " << text(p["ended_at"]) << "\n";
    if (j["result"].is_object()) {
        const json& r = j["result"];
        out << "result: flow rate " << number(r["flow_rate_kg_s"], 4) << " kg/s (Beverloo "
            << number(r["beverloo_kg_s"], 4) << "), " << (r["jammed"].get<bool>() ? "jammed" : "not jammed")
            << ", porosity " << number(r["porosity"], 4) << ", " << text(r["particle_count"]) << " particles\n";
    }
    // Where it ran: the host, its Slurm job (array job _ task) and the CPUs and memory it had.
    auto machine = [](const json& a) {
        std::string where = text(a["host"]);
        const json& slurm = a.value("slurm", json());
        if (slurm.is_object()) {
            where += " slurm " + text(slurm["job_id"]);
            if (slurm["array_job_id"].is_number())
                where += " (" + text(slurm["array_job_id"]) + "_" + text(slurm["array_task_id"]) + ")";
        }
        if (a.value("cpus", json()).is_number()) where += ", " + text(a["cpus"]) + " cpu";
        if (a.value("memory_bytes", json()).is_number()) {
            char gib[32];
            std::snprintf(gib, sizeof gib, "%.1f GiB", a["memory_bytes"].get<double>() / (1 << 30));
            where += ", " + std::string(gib);
        }
        return where;
    };
    Table t({"ATTEMPT", "STATE", "WORKER", "MACHINE", "ENGINE", "RESUMED", "STARTED", "ENDED", "ERROR"});
    for (const auto& a : j["attempts"])
        t.add({std::to_string(a["number"].get<int>()), text(a["state"]), text(a["worker_id"]), machine(a),
               text(a["engine_version"]), a["resumed_from_checkpoint"].get<bool>() ? "yes" : "no",
               text(a["started_at"]), text(a["ended_at"]), text(a["error"])});
    out << "\n" << t.str();
    return out.str();
}

std::string format_results(const json& results) {
    std::ostringstream out;
    out << "results of study " << results["study_id"].get<long long>() << " (" << text(results["study"]) << ")\n";
    Table t({"CASE", "DR", "FINES", "DONE", "FLOW RATE [kg/s]", "BEVERLOO [kg/s]", "JAMMED", "POROSITY",
             "LIMIT 4/(4+DR)"});
    for (const auto& c : results["cases"]) {
        std::string jammed = c["replicates_done"].get<int>() == 0 ? "-"
                             : c["jammed"].get<bool>() ? "yes (" + std::to_string(c["jammed_replicates"].get<int>()) + ")"
                                                       : "no";
        t.add({text(c["case"]), general(c["diameter_ratio"]), general(c["fines_fraction"]),
               std::to_string(c["replicates_done"].get<int>()) + "/" + std::to_string(c["replicates"].get<int>()),
               mean_spread(c["flow_rate_kg_s"], 4), mean_spread(c["beverloo_kg_s"], 4), jammed,
               mean_spread(c["porosity"], 4), number(c["arteaga_tuzun_limit"], 3)});
    }
    out << t.str();
    bool any_spread = false;
    for (const auto& c : results["cases"])
        any_spread = any_spread || (c["flow_rate_kg_s"].is_object() && c["flow_rate_kg_s"]["spread"].is_number());
    if (any_spread) out << "± sample standard deviation over the replicates done; - where there is no figure\n";
    return out.str();
}

std::string format_measured(const json& m) {
    std::ostringstream out;
    out << "measured data of study " << m["study_id"].get<long long>() << ": version " << m["version"].get<int>()
        << " of " << m["versions"].get<int>() << " (" << text(m["format"]) << ", uploaded " << text(m["uploaded_at"])
        << ")\n";
    Table t({"MIXTURE", "DR", "FINES", "CASE", "ROWS"});
    for (const auto& x : m["mixtures"]) {
        std::string rows;
        for (const auto& [q, n] : x["quantities"].items()) rows += (rows.empty() ? "" : ", ") + q + " " + n.dump();
        t.add({text(x["mixture"]), general(x["dr"]), general(x["fines_fraction"]), text(x["case"]), rows});
    }
    out << t.str();
    return out.str();
}

std::string format_diagnosis_progress(const json& d) {
    const json& p = d["progress"];
    std::ostringstream out;
    out << "diagnosis " << d["id"].get<long long>() << ": " << text(d["status"]);
    if (p["stage"].is_string() && p["stage"] != d["status"]) out << ", " << text(p["stage"]);
    out << ", " << p["runs_done"].get<int>() << "/" << p["runs_planned"].get<int>() << " runs ("
        << percent(p["fraction"]) << ")";
    if (p["message"].is_string()) out << ": " << text(p["message"]);
    out << "\n";
    return out.str();
}

std::string format_diagnosis(const json& d) {
    std::ostringstream out;
    out << format_diagnosis_progress(d) << "study " << d["study_id"].get<long long>() << ", measured version "
        << d["measured_version"].get<int>() << ", runs " << counts_line(d["jobs"]) << ", created "
        << text(d["created_at"]) << "\n";
    if (d["error"].is_string()) out << "error: " << text(d["error"]) << "\n";
    if (d["verdict"].is_string()) out << "verdict: " << text(d["verdict"]) << "\n";
    if (d["summary"].is_string()) out << text(d["summary"]) << "\n";
    return out.str();
}

std::string format_diagnoses(const json& list) {
    const json& all = list["diagnoses"];
    if (all.empty()) return "no diagnoses\n";
    Table t({"ID", "STATUS", "STAGE", "RUNS", "PROGRESS", "VERDICT", "CREATED"});
    for (const auto& d : all)
        t.add({std::to_string(d["id"].get<long long>()), text(d["status"]), text(d["progress"]["stage"]),
               std::to_string(d["progress"]["runs_done"].get<int>()) + "/" +
                   std::to_string(d["progress"]["runs_planned"].get<int>()),
               percent(d["progress"]["fraction"]), text(d["verdict"]), text(d["created_at"])});
    return t.str();
}

}  // namespace granary::client
