#pragma once
// Measured data and quick diagnosis options for the small study (test_env.hpp): the measured
// curves are what the fake runner (fake_runner.hpp) simulates, so the baseline fits them.
#include <cstdio>
#include <string>

#include <nlohmann/json.hpp>

namespace granary::testing {

// Mixtures A-D = the small study's cases (DR 2.16 and 3 x fines 0.1 and 0.3): five fines-ratio
// samples and one flow-rate row each.
inline std::string small_measured_csv() {
    std::string out = "mixture,dr,fines_fraction,quantity,x,y\n";
    const char* names[] = {"A", "B", "C", "D"};
    int k = 0;
    for (double dr : {2.16, 3.0})
        for (double fines : {0.1, 0.3}) {
            const char* m = names[k++];
            char line[160];
            for (int i = 1; i <= 5; ++i) {
                std::snprintf(line, sizeof line, "%s,%g,%g,fines_ratio,%g,%g\n", m, dr, fines, 0.2 * i,
                              i == 5 ? 1.15 : 1.0 + 0.1 * (3 - i));
                out += line;
            }
            std::snprintf(line, sizeof line, "%s,%g,%g,flow_rate,0,%g\n", m, dr, fines, 0.1 + 0.01 * dr - 0.02 * fines + 0.002);
            out += line;
        }
    return out;
}

// The cheapest diagnosis: 4 cases x 2 baseline replicates (agreement at those 2), then, unless
// the baseline agrees, one probe of one candidate on the 2 training cases (and 2 held-out runs
// if it beats the baseline): 8, 10 or 12 runs, more where the baseline is marginal.
inline nlohmann::json quick_diagnosis_options() {
    return {{"candidates", {"pair_rolling"}},
            {"baseline_replicates", 2},
            {"agreement_replicates", 2},
            {"fit_replicates", 1},
            {"probes_per_parameter", 1},
            {"refine_steps", 0}};
}

}  // namespace granary::testing
