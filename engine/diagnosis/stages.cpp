#include "diagnosis/stages.hpp"

#include <algorithm>
#include <chrono>
#include <stdexcept>

namespace granary::diagnosis {

std::vector<SiloResult> StageRunner::run(const std::vector<SiloCase>& cases, const std::string& stage,
                                         const std::string& message) {
    std::vector<SiloResult> all;
    const int step = static_cast<int>(cases.size());
    auto slot = std::find_if(spent.begin(), spent.end(), [&](const StageSpend& s) { return s.stage == stage; });
    if (slot == spent.end()) {
        spent.push_back({stage, 0, 0.0});
        slot = spent.end() - 1;
    }
    const std::size_t slot_index = static_cast<std::size_t>(slot - spent.begin());
    const std::size_t chunk = opt.max_runs_per_batch > 0 ? static_cast<std::size_t>(opt.max_runs_per_batch) : cases.size();
    for (std::size_t start = 0; start < cases.size(); start += chunk) {
        if (opt.stop_requested && opt.stop_requested->load()) throw DiagnosisCancelled();
        const std::vector<SiloCase> batch(cases.begin() + start, cases.begin() + std::min(cases.size(), start + chunk));
        report(stage, message + " (" + std::to_string(batch.size()) + " runs)", static_cast<int>(start), step);
        const auto t0 = std::chrono::steady_clock::now();
        std::vector<SiloResult> got = runner(batch);
        const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        if (got.size() != batch.size())
            throw std::runtime_error("diagnosis runner returned " + std::to_string(got.size()) + " results for " +
                                     std::to_string(batch.size()) + " cases");
        for (std::size_t i = 0; i < got.size(); ++i) got[i].case_name = batch[i].name;
        runs_done += static_cast<int>(batch.size());
        runner_seconds += seconds;
        spent[slot_index].runs += static_cast<int>(batch.size());
        spent[slot_index].wall_seconds += seconds;
        for (SiloResult& r : got) all.push_back(std::move(r));
    }
    report(stage, message + ": done", step, step);
    return all;
}

void StageRunner::report(const std::string& stage, const std::string& message, int step_done, int step_planned) {
    if (!progress) return;
    DiagnosisProgress p;
    p.stage = stage;
    p.message = message;
    p.runs_done = runs_done;
    p.runs_planned = std::max(runs_planned, runs_done);
    p.fraction = p.runs_planned ? static_cast<double>(runs_done) / p.runs_planned : 0.0;
    p.stage_runs_done = step_done;
    p.stage_runs_planned = step_planned;
    if (runs_done > 0) {
        p.seconds_per_run = runner_seconds / runs_done;
        p.eta_seconds = p.seconds_per_run * (p.runs_planned - runs_done);
        p.stage_eta_seconds = p.seconds_per_run * (step_planned - step_done);
    }
    progress(p);
}

std::vector<SiloCase> replicate(const std::vector<SiloCase>& cases, int replicates, std::uint64_t seed) {
    std::vector<SiloCase> out;
    for (const SiloCase& c : cases)
        for (int r = 0; r < replicates; ++r) {
            SiloCase x = c;
            x.replicate = r;
            x.run.seed = seed + static_cast<std::uint64_t>(r);
            out.push_back(std::move(x));
        }
    return out;
}

std::vector<SiloCase> as_replicate(const std::vector<SiloCase>& cases, int r, std::uint64_t seed) {
    std::vector<SiloCase> out = cases;
    for (SiloCase& x : out) {
        x.replicate = r;
        x.run.seed = seed + static_cast<std::uint64_t>(r);
    }
    return out;
}

std::vector<SiloCase> applied(const CandidateEffect& e, const std::vector<SiloCase>& cases, const std::vector<double>& p) {
    std::vector<SiloCase> out;
    for (const SiloCase& c : cases) out.push_back(e.apply(c, p));
    return out;
}

std::vector<SiloResult> case_major(const ReplicateRuns& runs, std::size_t replicates) {
    std::vector<SiloResult> out;
    if (runs.empty()) return out;
    const std::size_t n_cases = runs.front().size();
    for (std::size_t i = 0; i < n_cases; ++i)
        for (std::size_t r = 0; r < replicates && r < runs.size(); ++r) out.push_back(runs[r][i]);
    return out;
}

ReplicateRuns by_replicate(const std::vector<SiloResult>& results, std::size_t n_cases, std::size_t replicates) {
    if (results.size() != n_cases * replicates) throw std::logic_error("by_replicate: results do not match cases x replicates");
    ReplicateRuns out(replicates, std::vector<SiloResult>(n_cases));
    for (std::size_t i = 0; i < n_cases; ++i)
        for (std::size_t r = 0; r < replicates; ++r) out[r][i] = results[i * replicates + r];
    return out;
}

}  // namespace granary::diagnosis
