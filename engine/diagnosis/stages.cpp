#include "diagnosis/stages.hpp"

#include <algorithm>
#include <stdexcept>

namespace granary::diagnosis {

std::vector<SiloResult> StageRunner::run(const std::vector<SiloCase>& cases, const std::string& stage,
                                         const std::string& message) {
    std::vector<SiloResult> all;
    const std::size_t chunk = opt.max_runs_per_batch > 0 ? static_cast<std::size_t>(opt.max_runs_per_batch) : cases.size();
    for (std::size_t start = 0; start < cases.size(); start += chunk) {
        if (opt.stop_requested && opt.stop_requested->load()) throw DiagnosisCancelled();
        const std::vector<SiloCase> batch(cases.begin() + start, cases.begin() + std::min(cases.size(), start + chunk));
        report(stage, message + " (" + std::to_string(batch.size()) + " runs)");
        std::vector<SiloResult> got = runner(batch);
        if (got.size() != batch.size())
            throw std::runtime_error("diagnosis runner returned " + std::to_string(got.size()) + " results for " +
                                     std::to_string(batch.size()) + " cases");
        for (std::size_t i = 0; i < got.size(); ++i) got[i].case_name = batch[i].name;
        runs_done += static_cast<int>(batch.size());
        for (SiloResult& r : got) all.push_back(std::move(r));
    }
    report(stage, message + ": done");
    return all;
}

void StageRunner::report(const std::string& stage, const std::string& message) {
    if (!progress) return;
    DiagnosisProgress p;
    p.stage = stage;
    p.message = message;
    p.runs_done = runs_done;
    p.runs_planned = std::max(runs_planned, runs_done);
    p.fraction = p.runs_planned ? static_cast<double>(runs_done) / p.runs_planned : 0.0;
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

std::vector<SiloCase> applied(const CandidateEffect& e, const std::vector<SiloCase>& cases, const std::vector<double>& p) {
    std::vector<SiloCase> out;
    for (const SiloCase& c : cases) out.push_back(e.apply(c, p));
    return out;
}

}  // namespace granary::diagnosis
