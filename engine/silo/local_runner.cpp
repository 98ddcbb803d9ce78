#include "silo/local_runner.hpp"

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <fstream>
#include <future>
#include <random>
#include <sstream>
#include <string>

#include "silo/case_json.hpp"
#include "silo/result_json.hpp"
#include "silo/silo_run.hpp"

namespace granary::silo {

bool is_failed_run(const SiloResult& r) {
    return std::any_of(r.warnings.begin(), r.warnings.end(),
                       [](const std::string& w) { return w.rfind(kRunFailedWarning, 0) == 0; });
}

BatchRunner make_local_runner(int parallel_runs, int threads_per_run) {
    return [parallel_runs, threads_per_run](const std::vector<SiloCase>& cases) {
        std::vector<SiloResult> out(cases.size());
        std::atomic<std::size_t> next{0};
        const auto worker = [&] {
            for (;;) {
                const std::size_t i = next++;
                if (i >= cases.size()) return;
                SiloCase c = cases[i];
                if (threads_per_run > 0) c.run.threads = threads_per_run;
                try {
                    out[i] = run_silo_case(c);
                } catch (const std::exception& e) {
                    SiloResult r;
                    r.case_name = c.name;
                    r.replicate = c.replicate;
                    r.scale = c.scale;
                    r.warnings.push_back(std::string(kRunFailedWarning) + e.what());
                    out[i] = std::move(r);
                }
            }
        };
        std::vector<std::future<void>> workers;
        const int n = std::max(1, std::min<int>(parallel_runs, static_cast<int>(cases.size())));
        for (int k = 0; k < n; ++k) workers.push_back(std::async(std::launch::async, worker));
        for (auto& w : workers) w.get();
        return out;
    };
}

namespace {

namespace fs = std::filesystem;

// Slots a key may occupy: a digest collision moves a run to the next slot, never over another.
constexpr int kSlots = 8;

std::string fnv1a_hex(const std::string& text) {
    std::uint64_t h = 14695981039346656037ULL;
    for (unsigned char ch : text) h = (h ^ ch) * 1099511628211ULL;
    char buf[17];
    std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
    return buf;
}

fs::path slot_path(const fs::path& dir, const std::string& digest, int k) {
    std::string name = digest;
    if (k > 0) name += "-" + std::to_string(k);
    return dir / (name + ".json");
}

// The file's record, or null when it is missing or unreadable.
nlohmann::json read_record(const fs::path& p) {
    std::ifstream in(p);
    if (!in) return nullptr;
    try {
        return nlohmann::json::parse(in);
    } catch (const nlohmann::json::exception&) {
        return nullptr;
    }
}

bool same_key(const nlohmann::json& record, const std::string& engine_build, const nlohmann::json& case_json) {
    return record.is_object() && record.value("engine_build", "") == engine_build && record.contains("case") &&
           record["case"] == case_json && record.contains("result");
}

void write_atomically(const fs::path& p, const std::string& text) {
    static std::atomic<unsigned> serial{0};
    const fs::path tmp = p.string() + ".tmp-" + std::to_string(std::random_device{}()) + "-" + std::to_string(serial++);
    {
        std::ofstream out(tmp, std::ios::binary);
        out << text;
        out.close();
        if (!out) {
            std::error_code ignored;
            fs::remove(tmp, ignored);
            throw std::runtime_error("run cache: cannot write " + tmp.string());
        }
    }
    fs::rename(tmp, p);
}

}  // namespace

BatchRunner make_cached_runner(BatchRunner inner, fs::path directory, std::shared_ptr<RunCacheCounts> counts,
                               std::string engine_build) {
    if (!inner) throw std::invalid_argument("make_cached_runner: inner runner missing");
    if (!counts) counts = std::make_shared<RunCacheCounts>();
    return [inner = std::move(inner), dir = std::move(directory), counts, engine_build](const std::vector<SiloCase>& cases) {
        fs::create_directories(dir);
        std::vector<SiloResult> out(cases.size());
        std::vector<nlohmann::json> keys;
        std::vector<std::size_t> missing;
        for (std::size_t i = 0; i < cases.size(); ++i) {
            keys.push_back(case_to_json(cases[i]));
            const std::string digest = fnv1a_hex(engine_build + "\n" + keys[i].dump());
            bool found = false;
            for (int k = 0; k < kSlots && !found; ++k) {
                const nlohmann::json record = read_record(slot_path(dir, digest, k));
                if (record.is_null()) break;   // slots fill in order: the first free one ends the search
                if (!same_key(record, engine_build, keys[i])) continue;
                try {
                    out[i] = result_from_json(record["result"]);
                    found = true;
                } catch (const std::exception&) {
                    break;   // a damaged record: run the case again, and write it afresh below
                }
            }
            if (found) {
                ++counts->reused;
            } else {
                missing.push_back(i);
            }
        }
        if (missing.empty()) return out;
        std::vector<SiloCase> to_run;
        for (std::size_t i : missing) to_run.push_back(cases[i]);
        counts->run += static_cast<int>(to_run.size());
        std::vector<SiloResult> made = inner(to_run);
        if (made.size() != to_run.size())
            throw std::runtime_error("run cache: the runner returned " + std::to_string(made.size()) + " results for " +
                                     std::to_string(to_run.size()) + " cases");
        for (std::size_t m = 0; m < missing.size(); ++m) {
            const std::size_t i = missing[m];
            out[i] = std::move(made[m]);
            if (is_failed_run(out[i])) continue;
            const std::string digest = fnv1a_hex(engine_build + "\n" + keys[i].dump());
            const nlohmann::json record = {{"engine_build", engine_build}, {"case", keys[i]}, {"result", result_to_json(out[i])}};
            for (int k = 0; k < kSlots; ++k) {
                const fs::path p = slot_path(dir, digest, k);
                const nlohmann::json there = read_record(p);
                if (!there.is_null() && !same_key(there, engine_build, keys[i])) continue;   // another run's slot
                write_atomically(p, record.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
                break;
            }
        }
        return out;
    };
}

}  // namespace granary::silo
