// A step's force pass: the force lanes, then per particle the lanes' sums, the wall
// contacts, gravity and (optionally) the second half kick.
#include <omp.h>

#include <thread>

#include "dem/kernel_lanes.hpp"
#include "dem/system.hpp"

namespace granary::dem {

namespace {

[[gnu::always_inline]] inline ContactState wall_state(const ParticleStore& p, std::int32_t i, const Vec3& d,
                                                     double dist) {
    ContactState s;
    s.normal = d / dist;
    s.overlap = p.radius[i] - dist;
    s.radius_eff = p.radius[i];
    s.mass_eff = p.mass[i];
    s.lever_i = p.radius[i] - 0.5 * s.overlap;
    s.lever_j = 0.0;
    s.relative_velocity = p.velocity[i];
    s.omega_i = p.angular_velocity[i];
    s.omega_j = Vec3::Zero();
    s.rolling_rate = s.omega_i * (s.lever_i / (p.radius[i] - s.overlap));
    s.rolling_inertia = 1.4 * p.mass[i] * p.radius[i] * p.radius[i];
    return s;
}

}  // namespace

// The wall contacts of particle i (it has candidates), added to its force and torque.
template <class Rolling>
[[gnu::noinline]] void System::add_wall_forces(std::int32_t i, std::vector<WallTouch>& touches, std::vector<char>& used) {
    ParticleStore& p = particles;
    const bool advance = advance_histories_;
    const double dt = advance ? settings_.time_step_s : 0.0;  // history increment
    const std::int32_t begin = wall_contacts_.first[i], end = wall_contacts_.first[i + 1];
    used.assign(end - begin, 0);
    WallSlot* slots = &wall_contacts_.slots[begin];
    // Candidates of one wall are contiguous.
    for (std::int32_t c = begin; c < end;) {
        const std::int32_t w = wall_contacts_.candidate_wall[c];
        std::int32_t c_end = c;
        while (c_end < end && wall_contacts_.candidate_wall[c_end] == w) ++c_end;
        touches.clear();
        walls_[w]->touches(p.position[i], p.radius[i],
                           {wall_contacts_.candidate_primitive.data() + c, static_cast<std::size_t>(c_end - c)}, touches);
        for (const WallTouch& t : touches) {
            int slot = -1;
            for (int k = 0; k < end - begin; ++k)
                if (slots[k].wall == w && slots[k].feature == t.feature) { slot = k; break; }
            if (slot < 0)
                for (int k = 0; k < end - begin; ++k)
                    if (slots[k].wall < 0 && !used[k]) { slot = k; break; }
            if (slot < 0) continue;  // more touches than candidates: cannot happen
            used[slot] = 1;
            if (advance) {  // (a recomputation of stale forces leaves the slots as they are)
                slots[slot].wall = w;
                slots[slot].feature = t.feature;
            }
            const Vec3 d = p.position[i] - t.point;
            const double dist = d.norm();
            if (dist <= 0.0) continue;
            const ContactState s = wall_state(p, i, d, dist);
            ContactHistory h = slots[slot].history;
            const ContactResponse r = HertzHistoryContact<Rolling>::evaluate(
                KernelConstants(materials.pair(p.type[i], walls_[w]->material_type())), s, dt,
                settings_.rolling_parameters, h);
            if (advance) slots[slot].history = h;
            p.force[i] += r.force_i;
            p.torque[i] += r.torque_i;
        }
        c = c_end;
    }
    if (advance)
        for (int k = 0; k < end - begin; ++k)
            if (!used[k]) slots[k] = WallSlot{};  // separated: history reset
}

template <class Rolling>
void System::wall_forces_gravity_and_kick(bool kick, std::int64_t begin, std::int64_t end, WallScratch& scratch) {
    ParticleStore& p = particles;
    const Vec3 g = settings_.gravity_m_s2;
    const double half_dt = 0.5 * settings_.time_step_s;
    // The streamed arrays, read through local pointers: the stores to force and velocity
    // cannot then alias the vectors' own pointers, which would be reloaded at every particle.
    Vec3* const force = p.force.data();
    Vec3* const torque = p.torque.data();
    Vec3* const velocity = p.velocity.data();
    Vec3* const angular_velocity = p.angular_velocity.data();
    const double* const mass = p.mass.data();
    const double* const inv_mass = p.inv_mass.data();
    const double* const inv_inertia = p.inv_inertia.data();
    const std::int32_t* const wall_first = wall_contacts_.first.data();
    // Called inside force_pass, by the threads of its region, for chunks of particles. Each
    // particle's sum is its own, so any split gives the same bits.
    for (std::int64_t i = begin; i < end; ++i) {
        if (i >= lane_reach_end_[0]) {  // lane 0 (these very arrays) zeroed only its reach
            force[i] = Vec3::Zero();
            torque[i] = Vec3::Zero();
        }
        // Fixed lane order. Outside its reach a lane's arrays hold zeros, and x + 0 == x for
        // every x these sums can hold (they start at +0, so none is -0).
        for (std::size_t l = 0; l < lane_force_.size(); ++l)
            if (i >= lane_reach_begin_[l + 1] && i < lane_reach_end_[l + 1]) {
                force[i] += lane_force_[l][i - lane_reach_begin_[l + 1]];
                torque[i] += lane_torque_[l][i - lane_reach_begin_[l + 1]];
            }
        if (wall_first[i] < wall_first[i + 1])
            add_wall_forces<Rolling>(static_cast<std::int32_t>(i), scratch.touches, scratch.used);
        force[i] += mass[i] * g;
        if (kick) {  // the second half kick, fused here to pass over the particles once
            velocity[i] += (half_dt * inv_mass[i]) * force[i];
            angular_velocity[i] += (half_dt * inv_inertia[i]) * torque[i];
        }
    }
}

void System::prepare_forces() {
    const std::size_t n = particles.size();
    kernel_lanes_ = kernel_lanes();  // (here, serially: a bad GRANARY_KERNEL_LANES throws out of the run)
    neighbors_.sync_live();
    size_kinematics(n);
    copy_kinematics_first_ = !kinematics_fresh_;
    kinematics_fresh_ = false;
    const int lanes = settings_.force_lanes;
    for (int lane = 0; lane < lanes; ++lane) lane_done_[lane].store(0, std::memory_order_relaxed);
    if (active_threads_ > lanes) {
        if (segments_cut_for_ != active_threads_) cut_segments(active_threads_);
        for (int lane = 0; lane < lanes; ++lane) {
            lane_segments_left_[lane].store(lane_segment_begin_[lane + 1] - lane_segment_begin_[lane], std::memory_order_relaxed);
            lane_segments_zeroed_[lane].store(0, std::memory_order_relaxed);
        }
    }
    reset_particle_chunks();
}

// Thread `thread` of the region's `threads`: the lanes (one thread each), then walls, gravity
// and the kick.
template <class Rolling>
bool System::force_pass(bool kick, bool drift_next, int thread, int threads) {
    const int lanes = settings_.force_lanes;
    const auto [own_begin, own_end] = particle_block(thread, threads);
    if (copy_kinematics_first_) {
        for (std::int64_t i = own_begin; i < own_end; ++i) copy_kinematics(i);
#pragma omp barrier
    }
    // No barrier right after the lanes: see below.
    if (threads > lanes && segments_cut_for_ == threads) {  // one sub-segment each
#pragma omp for schedule(static, 1) nowait
        for (int s = 0; s < threads; ++s) sum_segment(s);
    } else {
#pragma omp for schedule(static, 1) nowait
        for (int lane = 0; lane < lanes; ++lane) {
            // Each lane zeroes its own sums, in parallel, over its reach (beyond lane 0's, the
            // wall pass zeroes particles.force, the totals).
            const LaneSums sums = lane_sums(lane);
            const std::int32_t from = lane_reach_begin_[lane] - sums.first, to = lane_reach_end_[lane] - sums.first;
            std::fill(sums.force + from, sums.force + to, Vec3::Zero());
            std::fill(sums.torque + from, sums.torque + to, Vec3::Zero());
            pair_forces_of_lane({lane_begin_[lane], lane_begin_[lane + 1]}, sums, nullptr);
            lane_done_[lane].store(1, std::memory_order_release);
        }
    }
    // A chunk of the wall pass is ready once the lanes that write its particles are done: a
    // thread done with its lane does those of its block that no running lane writes, then the
    // rest as their lanes finish. Waiting, it yields, as MPI ranks polling with
    // mpi_yield_when_idle do, rather than sleeping at a barrier: waking a sleeping thread costs
    // tens of microseconds, a sizeable part of a step.
    auto lanes_done_over = [&](std::int64_t begin, std::int64_t end) {
        for (int lane = 0; lane < lanes; ++lane)
            if (begin < lane_reach_end_[lane] && end > lane_reach_begin_[lane] &&
                !lane_done_[lane].load(std::memory_order_acquire))
                return false;
        return true;
    };
    // (The same readiness lets a chunk drift: no running lane reads its kinematics either.)
    WallScratch scratch;
    const bool resized = lists_outgrown();
    bool moved = false;
    auto wall_pass = [&](std::int64_t begin, std::int64_t end) {
        wall_forces_gravity_and_kick<Rolling>(kick, begin, end, scratch);
        if (drift_next) moved = drift_chunk(begin, end, resized) || moved;
    };
    while (particle_chunks_.take_ready(own_begin, own_end, lanes_done_over, wall_pass)) std::this_thread::yield();
    return moved;
}

bool System::force_pass(bool kick, bool drift_next, int thread, int threads) {
    switch (settings_.rolling) {
        case RollingModel::none: return force_pass<NoRolling>(kick, drift_next, thread, threads);
        case RollingModel::epsd2: return force_pass<Epsd2Rolling>(kick, drift_next, thread, threads);
        case RollingModel::cdt: return force_pass<CdtRolling>(kick, drift_next, thread, threads);
        case RollingModel::epsd: return force_pass<EpsdRolling>(kick, drift_next, thread, threads);
    }
    return false;
}

void System::finish_forces(bool kick) {
    if (!clumps.empty()) {
        clumps.collect_forces(particles);
        if (kick) clumps.kick(particles, 0.5 * settings_.time_step_s);
    }
    forces_current_ = true;
}

void System::compute_forces(bool kick) {
    prepare_forces();
#pragma omp parallel num_threads(active_threads_)
    force_pass(kick, false, omp_get_thread_num(), omp_get_num_threads());
    finish_forces(kick);
}

}  // namespace granary::dem
