#include "silo/silo_run.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <optional>
#include <stdexcept>

#include "analysis/correlations.hpp"
#include "analysis/fit.hpp"
#include "analysis/segregation.hpp"
#include "dem/archive.hpp"
#include "silo/bed_porosity.hpp"
#include "silo/outlet_counter.hpp"
#include "silo/silo_model.hpp"
#include "silo/snapshot_series.hpp"
#include "silo/study.hpp"

namespace granary::silo {

namespace {

using Clock = std::chrono::steady_clock;

enum class Phase : int { fill = 0, settle = 1, discharge = 2, done = 3 };

const char* phase_name(Phase p) {
    switch (p) {
        case Phase::fill: return "fill";
        case Phase::settle: return "settle";
        case Phase::discharge: return "discharge";
        case Phase::done: return "done";
    }
    return "?";
}

// Everything the run decides with, beyond the DEM system itself: checkpointed with it.
struct RunState {
    Phase phase = Phase::fill;
    std::vector<std::string> warnings;   // raised while running (the model's own are rebuilt on resume)
    std::deque<dem::PlannedParticle> plan;
    long long planned_total = 0;
    double phase_start_s = 0.0;
    double discharge_start_s = 0.0;
    double last_outflow_s = 0.0;
    double next_sample_s = 0.0;
    std::size_t events_seen = 0;
    bool jammed = false;
    PorosityMeasurement porosity;
    std::vector<TimeSample> series;
    std::vector<double> fill_mass_kg;    // per species, after settling
    std::vector<long long> fill_count;
    double fill_time_s = 0.0, settle_time_s = 0.0;
    std::vector<double> snapshot_times;  // simulated times of the VTK snapshots written so far
    double next_snapshot_s = 0.0;
};

void transfer(RunState& s, dem::Archive& ar) {
    ar.tag("RUNS");
    ar.transfer(s.phase);
    std::vector<dem::PlannedParticle> plan(s.plan.begin(), s.plan.end());
    ar.transfer(plan);
    if (ar.loading()) s.plan.assign(plan.begin(), plan.end());
    ar.transfer(s.planned_total);
    ar.transfer(s.phase_start_s); ar.transfer(s.discharge_start_s); ar.transfer(s.last_outflow_s);
    ar.transfer(s.next_sample_s); ar.transfer(s.events_seen); ar.transfer(s.jammed); ar.transfer(s.porosity);
    s.series.resize(ar.size(s.series.size(), 1ULL << 32, "time series length"));
    for (TimeSample& t : s.series) {
        ar.transfer(t.time_s); ar.transfer(t.discharged_kg); ar.transfer(t.inside_kg); ar.transfer(t.particles_inside);
    }
    ar.transfer(s.fill_mass_kg); ar.transfer(s.fill_count);
    ar.transfer(s.fill_time_s); ar.transfer(s.settle_time_s);
    ar.transfer(s.snapshot_times); ar.transfer(s.next_snapshot_s);
    s.warnings.resize(ar.size(s.warnings.size(), 10000, "warning count"));
    for (std::string& text : s.warnings) ar.transfer(text);
}

class SiloRun {
public:
    SiloRun(const SiloCase& c, const RunHooks& hooks)
        : case_(c), hooks_(hooks), model_(build_silo_model(c)), sys_(*model_.system),
          counter_(model_.layout.outlet_z_m, model_.layout.outlet_z_m - 0.05, species_of_type()) {
        sys_.add_hook(&counter_);
    }

    SiloResult run();

private:
    std::vector<int> species_of_type() const {
        std::vector<int> s(sys_.materials.type_count(), -1);
        for (std::size_t k = 0; k < model_.species_type.size(); ++k) s[model_.species_type[k]] = static_cast<int>(k);
        return s;
    }

    void start_fresh() {
        sys_.rng().reseed(case_.run.seed);
        state_.plan = dem::plan_insertion(model_.species, sys_.rng());
        state_.planned_total = static_cast<long long>(state_.plan.size());
        if (state_.planned_total == 0) throw std::invalid_argument("fill_mass_kg: too small for a single particle");
    }

    bool try_resume() {
        if (hooks_.checkpoint_path.empty() || !std::filesystem::exists(hooks_.checkpoint_path)) return false;
        std::ifstream in(hooks_.checkpoint_path, std::ios::binary);
        dem::Archive ar(in);
        transfer(ar);
        return true;
    }

    void checkpoint() const {
        if (hooks_.checkpoint_path.empty()) return;
        const std::string tmp = hooks_.checkpoint_path + ".tmp";
        {
            std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
            dem::Archive ar(out);
            const_cast<SiloRun&>(*this).transfer(ar);  // a writing archive only reads what it is given
            out.flush();
            if (!out) throw std::runtime_error("cannot write checkpoint " + tmp);
        }
        std::filesystem::rename(tmp, hooks_.checkpoint_path);  // atomic: never a half-written file
    }

    // The checkpoint: the system, the outlet counter, the run's own state.
    void transfer(dem::Archive& ar) {
        sys_.transfer(ar);
        counter_.transfer(ar);
        silo::transfer(state_, ar);
    }

    // One chunk of simulation in the current phase; returns when the phase may change.
    void advance_fill();
    void advance_settle();
    void advance_discharge();
    void record_sample();
    void start_snapshots();
    void maybe_snapshot(bool force);
    bool at_rest() const {
        const auto n = sys_.particles.size();
        return n > 0 && sys_.kinetic_energy() / static_cast<double>(n) < case_.run.settle_kinetic_energy_per_particle_j;
    }
    std::vector<double> inside_mass(long long& count) const;
    void report_progress(Clock::time_point start);
    // The fraction done at this process's first report: a resumed run's ETA extrapolates from
    // the work done since it resumed, not from the whole run's fraction over this process's time.
    double fraction_at_first_report_ = -1.0;
    SiloResult collect_results(double wall_seconds) const;

    const SiloCase& case_;
    const RunHooks& hooks_;
    SiloModel model_;
    dem::System& sys_;
    OutletCounter counter_;
    RunState state_;
    std::optional<SnapshotSeries> snapshots_;
};

void SiloRun::start_snapshots() {
    if (hooks_.snapshot_dir.empty() || !(case_.run.vtk_interval_s > 0)) return;
    snapshots_.emplace(hooks_.snapshot_dir, case_, state_.snapshot_times);
}

// At the end of a chunk (fill 2 ms, settle 10 ms, discharge one sample interval): snapshots land
// on the first chunk boundary at or after each multiple of run.vtk_interval_s.
void SiloRun::maybe_snapshot(bool force) {
    if (!snapshots_ || (!force && sys_.time() < state_.next_snapshot_s)) return;
    snapshots_->write(sys_.time(), sys_.particles);
    state_.snapshot_times = snapshots_->times();
    while (state_.next_snapshot_s <= sys_.time()) state_.next_snapshot_s += case_.run.vtk_interval_s;
}

void SiloRun::advance_fill() {
    const FillingSpec& f = case_.filling;
    const dem::CylinderRegion region{0.0, 0.0, f.region_radius_m, f.region_z_min_m, f.region_z_max_m};
    const dem::RegionInserter inserter(region, dem::Vec3(0, 0, f.initial_velocity_z_m_s));
    if (f.protocol == FillingProtocol::stream || state_.plan.empty()) {
        const int n = dem::particles_this_event(f.insertion_rate_per_s, f.insert_every_steps, sys_.settings().time_step_s,
                                                sys_.rng());
        inserter.insert(sys_, state_.plan, n, model_.species);
        sys_.run(f.insert_every_steps);
    } else {
        // Lab-like batches: pour one batch, let it come to rest, then the next.
        const long long per_batch = (state_.planned_total + f.batch_count - 1) / f.batch_count;
        long long remaining = std::min<long long>(per_batch, static_cast<long long>(state_.plan.size()));
        while (remaining > 0) {
            const int n = std::min<long long>(remaining, dem::particles_this_event(f.insertion_rate_per_s,
                                              f.insert_every_steps, sys_.settings().time_step_s, sys_.rng()));
            const auto before = state_.plan.size();
            inserter.insert(sys_, state_.plan, n, model_.species);
            remaining -= static_cast<long long>(before - state_.plan.size());
            sys_.run(f.insert_every_steps);
        }
        const double batch_start = sys_.time();
        while (sys_.time() - batch_start < case_.run.max_settle_time_s && !at_rest()) sys_.run(1000);
    }
    if (state_.plan.empty() || sys_.time() > case_.run.max_fill_time_s) {
        if (!state_.plan.empty())
            throw std::runtime_error("filling: " + std::to_string(state_.plan.size()) +
                                     " particles could not be inserted within run.max_fill_time_s");
        state_.fill_time_s = sys_.time();
        state_.phase = Phase::settle;
        state_.phase_start_s = sys_.time();
    }
}

void SiloRun::advance_settle() {
    sys_.run(1000);
    const bool timed_out = sys_.time() - state_.phase_start_s > case_.run.max_settle_time_s;
    if (!at_rest() && !timed_out) return;
    if (timed_out) state_.warnings.push_back("settle: kinetic energy still above the threshold at run.max_settle_time_s");
    state_.settle_time_s = sys_.time() - state_.phase_start_s;
    const auto& p = sys_.particles;
    state_.fill_mass_kg.assign(model_.species.size(), 0.0);
    state_.fill_count.assign(model_.species.size(), 0);
    const std::vector<int> sp = species_of_type();
    for (std::size_t i = 0; i < p.size(); ++i) {
        state_.fill_mass_kg[sp[p.type[i]]] += p.mass[i];           // a clump member: its share
        if (!p.is_member(i) || p.member[i] == 0) ++state_.fill_count[sp[p.type[i]]];   // grains
    }
    state_.porosity = measure_bed_porosity(p, model_.layout, 2.0 * model_.max_diameter_m);
    // Remove the stopper: discharge starts.
    sys_.set_wall_active(model_.stopper_wall, false);
    counter_.set_counting(true);
    state_.phase = Phase::discharge;
    state_.discharge_start_s = state_.last_outflow_s = state_.next_sample_s = sys_.time();
    record_sample();
}

std::vector<double> SiloRun::inside_mass(long long& count) const {
    std::vector<double> inside(model_.species.size(), 0.0);
    for (std::size_t k = 0; k < inside.size(); ++k) inside[k] = state_.fill_mass_kg[k] - counter_.discharged_mass(static_cast<int>(k));
    count = 0;
    for (long long c : state_.fill_count) count += c;
    count -= static_cast<long long>(counter_.events().size());   // one event per grain
    return inside;
}

void SiloRun::record_sample() {
    TimeSample t;
    t.time_s = sys_.time() - state_.discharge_start_s;
    t.inside_kg = inside_mass(t.particles_inside);
    for (std::size_t k = 0; k < model_.species.size(); ++k)
        t.discharged_kg.push_back(counter_.discharged_mass(static_cast<int>(k)));
    state_.series.push_back(std::move(t));
    state_.next_sample_s += case_.run.sample_interval_s;
}

void SiloRun::advance_discharge() {
    const double dt = sys_.settings().time_step_s;
    const long long steps = std::max<long long>(1, std::llround(case_.run.sample_interval_s / dt));
    sys_.run(steps);
    record_sample();
    if (counter_.events().size() > state_.events_seen) {
        state_.events_seen = counter_.events().size();
        state_.last_outflow_s = sys_.time();
    }
    long long inside = 0;
    inside_mass(inside);
    const double elapsed = sys_.time() - state_.discharge_start_s;
    if (inside == 0 || elapsed >= case_.run.max_discharge_time_s) {
        state_.phase = Phase::done;
    } else if (sys_.time() - state_.last_outflow_s >= case_.run.jam_time_s) {
        state_.jammed = true;
        state_.phase = Phase::done;
    }
}

void SiloRun::report_progress(Clock::time_point start) {
    if (!hooks_.on_progress) return;
    RunProgress pr;
    pr.phase = phase_name(state_.phase);
    pr.simulated_time_s = sys_.time();
    long long inside = 0;
    switch (state_.phase) {
        case Phase::fill:
            pr.fraction_done = 0.3 * (1.0 - static_cast<double>(state_.plan.size()) / static_cast<double>(state_.planned_total));
            inside = static_cast<long long>(sys_.particles.size());
            break;
        case Phase::settle:
            pr.fraction_done = 0.35;
            inside = static_cast<long long>(sys_.particles.size());
            break;
        case Phase::discharge: {
            inside_mass(inside);
            double fill = 0.0;
            for (double m : state_.fill_mass_kg) fill += m;
            double out = 0.0;
            for (std::size_t k = 0; k < model_.species.size(); ++k) out += counter_.discharged_mass(static_cast<int>(k));
            pr.fraction_done = 0.4 + 0.6 * std::max(out / fill, (sys_.time() - state_.discharge_start_s) / case_.run.max_discharge_time_s);
            break;
        }
        case Phase::done: pr.fraction_done = 1.0; break;
    }
    pr.particles_inside = inside;
    pr.particles_simulated = static_cast<long long>(sys_.particles.size());
    if (state_.phase == Phase::discharge || state_.phase == Phase::done)
        pr.discharge_time_s = sys_.time() - state_.discharge_start_s;
    const double wall = std::chrono::duration<double>(Clock::now() - start).count();
    if (fraction_at_first_report_ < 0) fraction_at_first_report_ = pr.fraction_done;
    const double done_here = pr.fraction_done - fraction_at_first_report_;
    if (done_here > 0.01) pr.eta_s = wall * (1.0 - pr.fraction_done) / done_here;
    hooks_.on_progress(pr);
}

SiloResult SiloRun::collect_results(double wall_seconds) const {
    SiloResult r;
    r.case_name = case_.name;
    r.replicate = case_.replicate;
    r.scale = case_.scale;
    for (std::size_t k = 0; k < model_.species.size(); ++k) {
        r.fill.push_back({case_.species[k].name, model_.species[k].target_mass_kg, state_.fill_mass_kg[k], state_.fill_count[k]});
        r.particle_count += state_.fill_count[k];
    }
    r.fill_time_s = state_.fill_time_s;
    r.settle_time_s = state_.settle_time_s;
    r.discharge_time_s = sys_.time() - state_.discharge_start_s;
    r.jammed = state_.jammed;
    long long inside = 0;
    for (double m : inside_mass(inside)) r.mass_left_kg += m;
    r.porosity = state_.porosity.valid ? state_.porosity.porosity : std::nan("");
    const double particle_density = case_.species[0].material.density_kg_m3;
    r.bulk_density_kg_m3 = state_.porosity.valid ? (1.0 - r.porosity) * particle_density : std::nan("");
    r.series = state_.series;
    r.steps = sys_.step_count();
    r.wall_seconds = wall_seconds;
    r.warnings = model_.warnings;
    r.warnings.insert(r.warnings.end(), state_.warnings.begin(), state_.warnings.end());
    if (!state_.porosity.valid)
        r.warnings.push_back("porosity: not measured, the settled bed is too shallow for an interior region (" +
                             std::to_string(2.0 * model_.max_diameter_m) +
                             " m from the walls and the free surface); bulk density and Beverloo's prediction "
                             "are therefore not given either");

    // Flow rate: straight-line fit of discharged mass vs time over the steady window.
    std::vector<double> t, m;
    for (const TimeSample& s : state_.series) {
        t.push_back(s.time_s);
        double total = 0.0;
        for (double d : s.discharged_kg) total += d;
        m.push_back(total);
    }
    if (!r.jammed) {
        const analysis::FlowRateFit fit = analysis::fit_flow_rate(t, m, case_.run.flow_fit_low, case_.run.flow_fit_high);
        r.flow.valid = fit.valid;
        r.flow.rate_kg_s = fit.line.slope;
        r.flow.intercept_kg = fit.line.intercept;
        r.flow.r_squared = fit.line.r_squared;
        r.flow.window_start_s = fit.t_start_s;
        r.flow.window_end_s = fit.t_end_s;
    }

    std::vector<double> diameters, fractions;
    for (const SpeciesSpec& s : case_.species) {
        diameters.push_back(s.diameter_m);
        fractions.push_back(s.mass_fraction);
    }
    // What a run cannot give is NaN (stored as NULL, shown empty), never a zero that reads as a figure.
    r.beverloo_kg_s = std::nan("");
    r.arteaga_tuzun_limit = std::nan("");
    if (state_.porosity.valid) {
        try {
            r.beverloo_kg_s = analysis::beverloo_flow_rate(r.bulk_density_kg_m3, case_.geometry.outlet_diameter_m,
                                                           analysis::mass_weighted_mean_diameter(diameters, fractions));
        } catch (const std::exception& e) {
            r.warnings.push_back(std::string("beverloo: ") + e.what());
        }
    }
    if (case_.species.size() == 2) {
        r.arteaga_tuzun_limit = analysis::arteaga_tuzun_limit(case_.diameter_ratio);
        analysis::DischargeEvents ev;
        for (const OutletEvent& e : counter_.events()) {
            ev.time_s.push_back(e.time_s);
            ev.is_fines.push_back(e.species == 1);
            ev.mass_kg.push_back(e.mass_kg);
        }
        if (!ev.time_s.empty()) {
            const auto samples = case_.run.segregation_slice_s > 0
                                     ? analysis::cut_trolley_samples_every(ev, case_.run.segregation_slice_s)
                                     : analysis::cut_trolley_samples(ev, case_.run.segregation_samples);
            for (const auto& s : samples)
                r.segregation.push_back({s.mass_kg, s.fines_fraction, s.fines_ratio, s.cumulative_mass_ratio});
        }
    }
    return r;
}

SiloResult SiloRun::run() {
    const auto start = Clock::now();
    if (!try_resume()) start_fresh();
    start_snapshots();
    auto last_progress = Clock::now(), last_checkpoint = Clock::now();
    while (state_.phase != Phase::done) {
        switch (state_.phase) {
            case Phase::fill: advance_fill(); break;
            case Phase::settle: advance_settle(); break;
            case Phase::discharge: advance_discharge(); break;
            case Phase::done: break;
        }
        maybe_snapshot(state_.phase == Phase::done);
        const auto now = Clock::now();
        if (std::chrono::duration<double>(now - last_progress).count() >= hooks_.progress_every_s) {
            report_progress(start);
            last_progress = now;
        }
        if (hooks_.stop_requested && hooks_.stop_requested->load()) {
            checkpoint();
            throw RunInterrupted();
        }
        if (!hooks_.checkpoint_path.empty() &&
            std::chrono::duration<double>(now - last_checkpoint).count() >= hooks_.checkpoint_every_s) {
            checkpoint();
            last_checkpoint = now;
        }
    }
    report_progress(start);
    return collect_results(std::chrono::duration<double>(Clock::now() - start).count());
}

}  // namespace

SiloResult run_silo_case(const SiloCase& c, const RunHooks& hooks) {
    // A case payload is read without range checks; the thread count is the one that can take
    // the process down (the OpenMP runtime crashes) instead of failing the case.
    if (c.run.threads < 1 || c.run.threads > kMaxThreads)
        throw StudyError("/run/threads", "must lie in [1, " + std::to_string(kMaxThreads) + "] (got " +
                                             std::to_string(c.run.threads) + ")");
    SiloRun run(c, hooks);
    return run.run();
}

}  // namespace granary::silo
