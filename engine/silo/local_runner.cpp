#include "silo/local_runner.hpp"

#include <algorithm>
#include <atomic>
#include <exception>
#include <future>
#include <string>

#include "silo/silo_run.hpp"

namespace granary::silo {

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
                    r.warnings.push_back(std::string("run failed: ") + e.what());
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

}  // namespace granary::silo
