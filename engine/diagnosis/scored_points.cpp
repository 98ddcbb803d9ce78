#include "diagnosis/scored_points.hpp"

#include <algorithm>
#include <cmath>

namespace granary::diagnosis {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
}  // namespace

ScoredPoints scored_points(const ModelComparison& model, const ModelComparison& reference,
                           const std::set<std::string>& cases, double robust_k) {
    ScoredPoints p;
    p.robust_k = robust_k;
    for (const CaseComparison& ref : reference.cases) {
        if (!cases.count(ref.case_name)) continue;
        const CaseComparison* mine = find_case(&model, ref.case_name);
        if (ref.fines_ratio && scored(*ref.fines_ratio)) {
            const std::size_t n = ref.fines_ratio->x.size();
            if (mine && mine->fines_ratio && scored(*mine->fines_ratio) && mine->fines_ratio->x.size() == n) {
                const CurveComparison& f = *mine->fines_ratio;
                for (std::size_t i = 0; i < n; ++i) {
                    p.residual.push_back(f.residual[i]);
                    p.sigma.push_back(f.sigma[i]);
                    p.measured_noise.push_back(f.measured_noise[i]);
                    p.dof.push_back(f.spread_dof[i]);
                    p.weight.push_back(ref.fines_ratio->evidence_fraction);
                    p.capped.push_back(1);
                }
            } else {
                p.complete = false;
                for (std::size_t i = 0; i < n; ++i) {
                    p.residual.push_back(kNaN);
                    p.sigma.push_back(kNaN);
                    p.measured_noise.push_back(kNaN);
                    p.dof.push_back(kNaN);
                    p.weight.push_back(ref.fines_ratio->evidence_fraction);
                    p.capped.push_back(1);
                }
            }
        }
        const auto scalar = [&](const ScalarComparison& r, const ScalarComparison* m) {
            if (!scored(r)) return;
            p.capped.push_back(0);
            p.weight.push_back(1.0);
            if (m && scored(*m)) {
                p.residual.push_back(m->residual);
                p.sigma.push_back(m->sigma);
                p.measured_noise.push_back(m->measured_noise);
                p.dof.push_back(m->spread_dof);
            } else {
                p.complete = false;
                p.residual.push_back(kNaN);
                p.sigma.push_back(kNaN);
                p.measured_noise.push_back(kNaN);
                p.dof.push_back(kNaN);
            }
        };
        scalar(ref.flow_rate, mine ? &mine->flow_rate : nullptr);
        scalar(ref.porosity, mine ? &mine->porosity : nullptr);
    }
    return p;
}

Difference chi_square_difference(const ScoredPoints& a, const ScoredPoints& b) {
    Difference d;
    if (!a.complete || !b.complete) {
        d.delta = a.complete ? -kInf : (b.complete ? kInf : kNaN);
        d.noise = kNaN;
        return d;
    }
    double var = 0.0;
    for (std::size_t i = 0; i < a.residual.size(); ++i) {
        d.delta += a.term(i) - b.term(i);
        const double rho = a.measured_noise[i] * a.measured_noise[i] / (a.sigma[i] * b.sigma[i]);
        var += a.weight[i] * 4.0 * (1.0 - std::min(rho * rho, 1.0)) *
               analysis::spread_difference_factor(std::min(a.dof[i], b.dof[i]));
    }
    d.noise = std::sqrt(var);
    return d;
}

}  // namespace granary::diagnosis
