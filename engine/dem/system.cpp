#include "dem/system.hpp"

#include <omp.h>

#include <algorithm>
#include <cstdlib>
#include <stdexcept>

namespace granary::dem {

System::System(const SystemSettings& s) : settings_(s), neighbors_(s.skin_m) {
    if (s.time_step_s <= 0) throw std::invalid_argument("time_step_s must be > 0");
    if (s.force_lanes < 1) throw std::invalid_argument("force_lanes must be >= 1");
    lane_done_ = std::make_unique<std::atomic<std::uint8_t>[]>(s.force_lanes);
    lane_segments_left_ = std::make_unique<std::atomic<int>[]>(s.force_lanes);
    lane_segments_zeroed_ = std::make_unique<std::atomic<int>[]>(s.force_lanes);
    if (s.skin_m < 0) throw std::invalid_argument("skin_m must be >= 0");
    neighbors_.set_speed_skin(s.skin_speed_time_s, s.skin_max_factor);
    // Benchmarking switch: GRANARY_FIXED_THREADS=1 turns the thread governor off (the requested
    // count is used throughout), e.g. to measure the 2-thread speed-up of a silo run.
    if (const char* e = std::getenv("GRANARY_FIXED_THREADS"); e && *e == '1') settings_.adapt_threads = false;
    set_threads(s.threads);
}

void System::set_threads(int t) {
    settings_.threads = std::max(1, t);
    governor_ = ThreadGovernor(settings_.threads);
    use_threads(settings_.threads);
}

void System::use_threads(int t) {
    active_threads_ = t;
    omp_set_num_threads(t);  // also used by the neighbour build
}

std::int64_t System::add_particle(const Vec3& x, const Vec3& v, double radius_m, int type) {
    if (radius_m <= 0) throw std::invalid_argument("particle radius must be > 0");
    rebuild_pending_ = true;
    forces_current_ = false;
    return particles.add(x, v, radius_m, type, materials.material(type).density_kg_m3);
}

std::int32_t System::add_clump(int shape, double scale_m, const Vec3& x, const Vec3& v, const Eigen::Quaterniond& q,
                               int type) {
    if (scale_m <= 0) throw std::invalid_argument("clump diameter must be > 0");
    if (shape < 0 || shape >= static_cast<int>(clumps.shapes.size())) throw std::invalid_argument("unknown clump shape");
    rebuild_pending_ = true;
    forces_current_ = false;
    return clumps.add(particles, shape, scale_m, x, v, q, type, materials.material(type).density_kg_m3);
}

int System::add_wall(std::unique_ptr<Wall> w) {
    walls_.push_back(std::move(w));
    rebuild_pending_ = true;
    forces_current_ = false;
    return wall_count() - 1;
}

void System::set_wall_active(int wall, bool active) {
    walls_.at(wall)->set_active(active);
    rebuild_pending_ = true;
    forces_current_ = false;
}

void System::refresh_pair_table() {
    const int types = materials.type_count();
    pair_table_.resize(types * types);
    for (int a = 0; a < types; ++a)
        for (int b = 0; b < types; ++b) pair_table_[a * types + b] = KernelConstants(materials.pair(a, b));
}

void System::rebuild() {
    // Particles are removed and re-sorted below: the packed copy is refilled before the forces.
    // Released meanwhile, it does not add to the rebuild's peak memory.
    size_kinematics(0);
    std::vector<char> remove(particles.size(), 0);
    for (StepHook* h : hooks_) h->select_removals(*this, remove);
    if (std::find(remove.begin(), remove.end(), 1) != remove.end()) {
        // A clump goes as a whole: one flagged member takes the others with it.
        std::vector<char> clump_gone(clumps.size(), 0);
        for (std::size_t i = 0; i < remove.size(); ++i)
            if (remove[i] && particles.is_member(i)) clump_gone[particles.clump[i]] = 1;
        for (std::size_t i = 0; i < remove.size(); ++i)
            if (particles.is_member(i) && clump_gone[particles.clump[i]]) remove[i] = 1;
        particles.remove_flagged(remove);
        if (!clumps.empty()) clumps.remove_flagged(clump_gone, particles);
    }
    neighbors_.build(particles);
    wall_contacts_.build(particles, walls_, neighbors_.half_skin);
    refresh_pair_table();

    split_lanes();
    find_lane_reach();
    rebuild_pending_ = false;
}

std::pair<std::int64_t, std::int64_t> System::particle_block(int t, int threads) const {
    const auto n = static_cast<std::int64_t>(particles.size());
    const bool one_lane_each = threads == settings_.force_lanes &&
                               lane_begin_.size() == static_cast<std::size_t>(threads) + 1 && lane_begin_.back() == n;
    if (one_lane_each) return {lane_begin_[t], lane_begin_[t + 1]};
    return {n * t / threads, n * (t + 1) / threads};
}

void System::reset_particle_chunks() {
    block_cuts_.clear();
    for (int t = 1; t < active_threads_; ++t) block_cuts_.push_back(particle_block(t, active_threads_).first);
    particle_chunks_.reset(static_cast<std::int64_t>(particles.size()), kParticleChunk, block_cuts_);
}

void System::prepare_drift() {
    size_kinematics(particles.size());
    reset_particle_chunks();
    drift_hooks_before();
}

void System::drift_hooks_before() {
    for (StepHook* hook : hooks_) hook->before_drift(*this);
}

bool System::lists_outgrown() const { return neighbors_.position_at_build.size() != particles.size(); }

bool System::drift_pass(int thread, int threads) {
    const bool resized = lists_outgrown();
    bool moved = false;
    const auto [own_begin, own_end] = particle_block(thread, threads);
    particle_chunks_.take_ready(own_begin, own_end, [](std::int64_t, std::int64_t) { return true; },
                                [&](std::int64_t begin, std::int64_t end) { moved = drift_chunk(begin, end, resized) || moved; });
    return moved;
}

bool System::drift_chunk(std::int64_t begin, std::int64_t end, bool lists_outgrown) {
    ParticleStore& p = particles;
    const double dt = settings_.time_step_s, h = 0.5 * dt;
    bool moved = false;
    for (std::int64_t i = begin; i < end; ++i) {
        p.velocity[i] += (h * p.inv_mass[i]) * p.force[i];
        p.angular_velocity[i] += (h * p.inv_inertia[i]) * p.torque[i];
        p.position[i] += dt * p.velocity[i];
        copy_kinematics(i);
        moved = moved || (!lists_outgrown && neighbors_.moved_too_far(i, p.position[i]));
    }
    for (StepHook* hook : hooks_) hook->after_drift_chunk(*this, begin, end);
    return moved;
}

bool System::finish_drift(bool moved) {
    ParticleStore& p = particles;
    const bool resized = lists_outgrown();
    kinematics_fresh_ = clumps.empty();
    if (!clumps.empty()) {  // members (drifted straight above, unkicked) are placed by their clumps
        clumps.kick_drift(p, settings_.time_step_s);
        for (std::size_t i = 0; i < p.size() && !moved && !resized; ++i)
            moved = p.is_member(i) && neighbors_.moved_too_far(i, p.position[i]);
    }
    time_s_ = static_cast<double>(++step_) * settings_.time_step_s;
    for (StepHook* h : hooks_) h->after_drift(*this);
    return moved || resized;
}

bool System::kick_drift() {
    prepare_drift();
    bool moved = false;
#pragma omp parallel reduction(|| : moved) num_threads(active_threads_)
    moved = drift_pass(omp_get_thread_num(), omp_get_num_threads());
    return finish_drift(moved);
}

void System::step() {
    if (rebuild_pending_) rebuild();
    if (!forces_current_) {
        // Stale forces (first step, or a particle or wall changed between steps): recompute
        // them from the stored histories without advancing them (zero history increment, and
        // nothing written back: the kernels work on copies): histories advance once per step,
        // below. LAMMPS/LIGGGHTS likewise skip the shear update in a run's setup force call.
        advance_histories_ = false;
        compute_forces(false);
        advance_histories_ = true;
    }
    const bool moved = kick_drift();  // half kick + drift, the clock, the hooks, the skin check
    if (rebuild_pending_ || moved) rebuild();
    compute_forces(true);  // forces, then the second half kick
}

int System::contact_count() const {
    int c = 0;
    const ParticleStore& p = particles;
    for (std::size_t i = 0; i + 1 < neighbors_.first.size(); ++i)
        for (std::int32_t k = neighbors_.first[i]; k < neighbors_.first[i + 1]; ++k) {
            const std::int32_t j = neighbors_.partner[k];  // never two members of one clump
            const double r = p.radius[i] + p.radius[j];
            if ((p.position[i] - p.position[j]).squaredNorm() < r * r) ++c;
        }
    return c;
}

}  // namespace granary::dem
