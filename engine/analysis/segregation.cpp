#include "analysis/segregation.hpp"

#include <algorithm>
#include <cmath>

#include "analysis/data_error.hpp"

namespace granary::analysis {

namespace {

void validate(const DischargeEvents& events) {
    if (events.time_s.empty()) throw DataError("time_s", "no discharge events");
    require_same_size(events.is_fines.size(), events.time_s.size(), "is_fines");
    require_same_size(events.mass_kg.size(), events.time_s.size(), "mass_kg");
    require_finite(events.time_s, "time_s");
    for (std::size_t i = 1; i < events.time_s.size(); ++i)
        if (events.time_s[i] < events.time_s[i - 1])
            throw DataError("time_s[" + std::to_string(i) + "]", "events must be in time order");
    for (std::size_t i = 0; i < events.mass_kg.size(); ++i)
        if (!(events.mass_kg[i] > 0.0) || !std::isfinite(events.mass_kg[i]))
            throw DataError("mass_kg[" + std::to_string(i) + "]", "must be a positive finite mass");
}

double duration(const DischargeEvents& events) { return events.time_s.back() - events.time_s.front(); }

std::vector<TrolleySample> bin_into_slices(const DischargeEvents& events, std::size_t count,
                                           double slice_s) {
    constexpr std::size_t kMaxSamples = 1'000'000;   // far beyond any strip; guards memory
    if (count > kMaxSamples) throw DataError("samples", "more than 1e6 samples requested");
    const double t0 = events.time_s.front();
    std::vector<double> mass(count, 0.0), fines(count, 0.0);
    for (std::size_t i = 0; i < events.time_s.size(); ++i) {
        const double position = slice_s > 0.0 ? (events.time_s[i] - t0) / slice_s : 0.0;
        // The last exit sits exactly on the final slice's end: keep it in that slice.
        const std::size_t bin = std::min(static_cast<std::size_t>(position), count - 1);
        mass[bin] += events.mass_kg[i];
        if (events.is_fines[i]) fines[bin] += events.mass_kg[i];
    }

    double total = 0.0, total_fines = 0.0;
    for (std::size_t b = 0; b < count; ++b) {
        total += mass[b];
        total_fines += fines[b];
    }
    if (total_fines == 0.0) throw DataError("is_fines", "no fines discharged; phi_F/phi_F0 is undefined");
    const double phi_f0 = total_fines / total;

    std::vector<TrolleySample> samples;
    double cumulative = 0.0;
    for (std::size_t b = 0; b < count; ++b) {
        cumulative += mass[b];
        if (mass[b] == 0.0) continue;
        TrolleySample s;
        s.t_start_s = t0 + static_cast<double>(b) * slice_s;
        s.t_end_s = t0 + static_cast<double>(b + 1) * slice_s;
        s.mass_kg = mass[b];
        s.fines_fraction = fines[b] / mass[b];
        s.fines_ratio = s.fines_fraction / phi_f0;
        s.cumulative_mass_ratio = cumulative / total;
        samples.push_back(s);
    }
    return samples;
}

}  // namespace

std::vector<TrolleySample> cut_trolley_samples(const DischargeEvents& events, std::size_t sample_count) {
    validate(events);
    if (sample_count == 0) throw DataError("sample_count", "must be at least 1");
    return bin_into_slices(events, sample_count, duration(events) / static_cast<double>(sample_count));
}

std::vector<TrolleySample> cut_trolley_samples_every(const DischargeEvents& events, double slice_s) {
    validate(events);
    if (!(slice_s > 0.0) || !std::isfinite(slice_s)) throw DataError("slice_s", "must be positive");
    // The tolerance keeps round-off in duration/slice (e.g. 0.3/0.1) from adding an empty slice.
    const double slices = std::clamp(std::ceil(duration(events) / slice_s - 1e-9), 1.0, 1e7);
    return bin_into_slices(events, static_cast<std::size_t>(slices), slice_s);
}

Curve fines_ratio_curve(const std::vector<TrolleySample>& samples) {
    Curve curve;
    for (const TrolleySample& s : samples) {
        curve.x.push_back(s.cumulative_mass_ratio);
        curve.y.push_back(s.fines_ratio);
    }
    return curve;
}

}  // namespace granary::analysis
