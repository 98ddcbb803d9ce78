#include "diagnosis/stages.hpp"

#include <algorithm>
#include <chrono>
#include <stdexcept>

namespace granary::diagnosis {

std::vector<SiloResult> StageRunner::run(const std::vector<SiloCase>& cases, const std::string& stage,
                                         const std::string& message) {
    std::vector<SiloResult> all;
    const int step = static_cast<int>(cases.size());
    StageSpend& spend = stage_spend(stage);
    const std::size_t chunk = opt.max_runs_per_batch > 0 ? static_cast<std::size_t>(opt.max_runs_per_batch) : cases.size();
    for (std::size_t start = 0; start < cases.size(); start += chunk) {
        const std::vector<SiloCase> batch(cases.begin() + start, cases.begin() + std::min(cases.size(), start + chunk));
        report(stage, message + " (" + std::to_string(batch.size()) + " runs)", static_cast<int>(start), step);
        std::vector<SiloResult> got = run_batch(batch, spend);
        rerun_jammed(batch, got, spend);
        for (SiloResult& r : got) all.push_back(std::move(r));
    }
    report(stage, message + ": done", step, step);
    return all;
}

StageSpend& StageRunner::stage_spend(const std::string& stage) {
    auto slot = std::find_if(spent.begin(), spent.end(), [&](const StageSpend& s) { return s.stage == stage; });
    if (slot != spent.end()) return *slot;
    spent.push_back({stage, 0, 0.0});
    return spent.back();
}

std::vector<SiloResult> StageRunner::run_batch(const std::vector<SiloCase>& batch, StageSpend& spend) {
    if (opt.stop_requested && opt.stop_requested->load()) throw DiagnosisCancelled();
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<SiloResult> got = runner(batch);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (got.size() != batch.size())
        throw std::runtime_error("diagnosis runner returned " + std::to_string(got.size()) + " results for " +
                                 std::to_string(batch.size()) + " cases");
    for (std::size_t i = 0; i < got.size(); ++i) got[i].case_name = batch[i].name;
    runs_done += static_cast<int>(batch.size());
    runner_seconds += seconds;
    spend.runs += static_cast<int>(batch.size());
    spend.wall_seconds += seconds;
    return got;
}

void StageRunner::rerun_jammed(const std::vector<SiloCase>& batch, std::vector<SiloResult>& got, StageSpend& spend) {
    for (int k = 1; k <= opt.jam_reruns; ++k) {
        std::vector<std::size_t> jammed;
        for (std::size_t i = 0; i < got.size(); ++i)
            if (got[i].jammed) jammed.push_back(i);
        if (jammed.empty()) return;
        std::vector<SiloCase> again;
        for (std::size_t i : jammed) {
            again.push_back(batch[i]);
            again.back().run.seed = jam_rerun_seed(batch[i].run.seed, k);
        }
        std::vector<SiloResult> rerun = run_batch(again, spend);
        spend.jam_reruns += static_cast<int>(again.size());
        for (std::size_t j = 0; j < jammed.size(); ++j) {
            rerun[j].replicate = got[jammed[j]].replicate;
            rerun[j].warnings.push_back("jam rerun: the run with seed " + std::to_string(batch[jammed[j]].run.seed) +
                                        " jammed; this one has seed " + std::to_string(again[j].run.seed));
            got[jammed[j]] = std::move(rerun[j]);
        }
    }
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
