#include "dem/system.hpp"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <exception>
#include <istream>
#include <ostream>
#include <stdexcept>
#include <thread>

#include "dem/binary_io.hpp"
#include "dem/lane_split.hpp"

namespace granary::dem {

System::System(const SystemSettings& s) : settings_(s), neighbors_(s.skin_m) {
    if (s.time_step_s <= 0) throw std::invalid_argument("time_step_s must be > 0");
    if (s.force_lanes < 1) throw std::invalid_argument("force_lanes must be >= 1");
    lane_done_ = std::make_unique<std::atomic<std::uint8_t>[]>(s.force_lanes);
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

// Lane boundaries balance the threads' whole steps: a lane's pairs, then (its owners being the
// thread's block) their walls, kick and drift. Each owner is costed from what the rebuild knows,
// in pair entries (the filter's unit): a touching pair (a history carried over) costs 5.4 more,
// the contact law; a particle with wall candidates 15; the per-particle passes 4. Fitted to
// per-thread timers (2 threads, `perf` case, 0.05 s from the beds at 0.2 s and 0.6 s of flow:
// the upper lane holds more touching pairs, the lower the hopper walls), the model gave each
// thread's time to 1 %; split by entries alone, one thread waited 6 % and 13 % of the step.
// The split depends on the state only: results stay the same for any thread count.
void System::split_lanes() {
    const std::int32_t n = static_cast<std::int32_t>(particles.size());
    const std::vector<std::int32_t>& first = neighbors_.first;
    const std::vector<std::uint8_t>& live = neighbors_.live;
    const std::vector<std::int32_t>& wall_first = wall_contacts_.first;
    constexpr double kTouchingPair = 5.4, kNearWall = 15.0, kParticlePasses = 4.0;
    auto cost = [&](std::int32_t i) {
        std::int32_t touching = 0;
        for (std::int32_t k = first[i]; k < first[i + 1]; ++k) touching += live[k];
        return (first[i + 1] - first[i]) + kTouchingPair * touching + kNearWall * (wall_first[i + 1] > wall_first[i]) +
               kParticlePasses;
    };
    lane_begin_ = split_evenly(n, settings_.force_lanes, cost);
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

namespace {
// A lane's sums cover its reach only. Their contents need not survive (each step zeroes them),
// so a larger reach gets a fresh allocation with some slack rather than a doubling; a smaller
// one keeps the capacity, as the reach changes a little at every rebuild.
void fit_lane_sums(std::vector<Vec3>& sums, std::size_t n) {
    if (n > sums.capacity()) {
        std::vector<Vec3> grown;
        grown.reserve(n + n / 16);
        sums.swap(grown);
    }
    sums.resize(n);
}
}  // namespace

void System::find_lane_reach() {
    const int lanes = settings_.force_lanes;
    lane_reach_begin_.assign(lanes, 0);
    lane_reach_end_.assign(lanes, 0);
    lane_force_.resize(lanes - 1);
    lane_torque_.resize(lanes - 1);
    // (A checkpoint written before the first build has no lanes yet: the next step builds them.)
    const bool lists_built = lane_begin_.size() == static_cast<std::size_t>(lanes) + 1 &&
                             neighbors_.first.size() > static_cast<std::size_t>(lane_begin_.back());
    if (lists_built) {
#pragma omp parallel for schedule(static, 1) num_threads(active_threads_)
        for (int lane = 0; lane < lanes; ++lane) {
            std::int32_t lo = lane_begin_[lane], hi = lane_begin_[lane + 1];
            // (The lane's entries are fixed first: hi grows in the loop. Bounded by it, the loop
            // ran on into the next lanes' entries, and lane 0's reach took in almost every particle.)
            const std::int32_t entries_begin = neighbors_.first[lo], entries_end = neighbors_.first[hi];
            for (std::int32_t k = entries_begin; k < entries_end; ++k) {
                lo = std::min(lo, neighbors_.partner[k]);
                hi = std::max(hi, neighbors_.partner[k] + 1);
            }
            lane_reach_begin_[lane] = lo;
            lane_reach_end_[lane] = hi;
        }
    }
    for (int lane = 1; lane < lanes; ++lane) {
        const std::size_t reach = lane_reach_end_[lane] - lane_reach_begin_[lane];
        fit_lane_sums(lane_force_[lane - 1], reach);
        fit_lane_sums(lane_torque_[lane - 1], reach);
    }
}

namespace {

// A pair contact seen from its owner i (per-owner values broadcast, T = double or Pack4), with
// the expressions grouped as in contact-model.md.
template <class T>
[[gnu::always_inline]] inline ContactStateOf<T> pair_state(const lanes::Vec3Of<T>& d, T ri, T rj, T mi, T mj,
                                                          const lanes::Vec3Of<T>& vi, const lanes::Vec3Of<T>& vj,
                                                          const lanes::Vec3Of<T>& wi, const lanes::Vec3Of<T>& wj) {
    ContactStateOf<T> s;
    const T dist = lanes::norm(d);
    s.normal = d / dist;
    s.overlap = ri + rj - dist;
    s.radius_eff = ri * rj / (ri + rj);
    s.mass_eff = mi * mj / (mi + mj);
    s.lever_i = ri - 0.5 * s.overlap;
    s.lever_j = rj - 0.5 * s.overlap;
    s.relative_velocity = vi - vj;
    s.omega_i = wi;
    s.omega_j = wj;
    s.rolling_rate = wi - wj;
    const T ai = mi * ri * ri;
    const T aj = mj * rj * rj;
    s.rolling_inertia = 1.4 * ai * aj / (ai + aj);  // (epsd only: dead code for the others)
    return s;
}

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

// The lane kernel is compiled twice: for the baseline x86-64, one contact at a time (T = double),
// and with AVX2 for four contacts per register (T = Pack4), chosen at run time. Both do the same
// IEEE operations in the same order on each contact (no FMA: target "avx2" does not enable it)
// and sum the results in list order, so both give the same bits.
template <class Rolling>
void System::pair_forces_lane(int lane, LaneSums sums) {
#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
    static const bool avx2 = [] {
        __builtin_cpu_init();
        return __builtin_cpu_supports("avx2") != 0;
    }();
    if (avx2) return pair_forces_lane_avx2<Rolling>(lane, sums);
#endif
    pair_forces_lane_body<Rolling, double>(lane, sums);
}

#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
template <class Rolling>
__attribute__((target("avx2"))) void System::pair_forces_lane_avx2(int lane, LaneSums sums) {
    pair_forces_lane_body<Rolling, lanes::Pack4>(lane, sums);
}
#endif

namespace {
// Up to width<T> touching pairs, gathered lane by lane from the packed kinematics.
template <class T>
struct PairGather {
    static constexpr int W = lanes::width<T>;
    alignas(32) double d[3][W], radius_i[W], radius_j[W], mass_i[W], mass_j[W];
    alignas(32) double velocity_i[3][W], velocity_j[3][W], omega_i[3][W], omega_j[3][W];
    alignas(32) double shear[3][W], rolling[3][W];
    alignas(32) double constants[6][W];

    template <class Kinematics>
    [[gnu::always_inline]] void set(int l, const Kinematics& ki, const Kinematics& kj, const KernelConstants& kc,
                                    const ContactHistory& h) {
        for (int c = 0; c < 3; ++c) {
            d[c][l] = ki.position[c] - kj.position[c];
            velocity_i[c][l] = ki.velocity[c];
            velocity_j[c][l] = kj.velocity[c];
            omega_i[c][l] = ki.angular_velocity[c];
            omega_j[c][l] = kj.angular_velocity[c];
            shear[c][l] = h.shear_displacement[c];
            rolling[c][l] = h.rolling_torque[c];
        }
        radius_i[l] = ki.radius;
        radius_j[l] = kj.radius;
        mass_i[l] = ki.mass;
        mass_j[l] = kj.mass;
        const double k[6] = {kc.normal_stiffness_factor, kc.normal_dashpot_stiffness, kc.tangential_stiffness_factor,
                             kc.damping_factor, kc.pc.sliding_friction, kc.pc.rolling_friction};
        for (int c = 0; c < 6; ++c) constants[c][l] = k[c];
    }
    static lanes::Vec3Of<T> vec(const double (&a)[3][W]) {
        return {lanes::load<T>(a[0]), lanes::load<T>(a[1]), lanes::load<T>(a[2])};
    }
};

[[gnu::always_inline]] inline Vec3 lane_of(const lanes::Vec3Of<double>& v, int) { return {v.x, v.y, v.z}; }
[[gnu::always_inline]] inline Vec3 lane_of(const lanes::Vec3Of<lanes::Pack4>& v, int l) { return {v.x[l], v.y[l], v.z[l]}; }
}  // namespace

template <class Rolling, class T>
[[gnu::always_inline]] inline void System::pair_forces_lane_body(int lane, LaneSums sums) {
    constexpr int W = lanes::width<T>;
    const bool advance = advance_histories_;
    const double dt = advance ? settings_.time_step_s : 0.0;  // history increment
    const int types = materials.type_count();
    const KernelConstants* pair_table = pair_table_.data();
    std::uint8_t* live = neighbors_.live.data();
    const std::int32_t* first = neighbors_.first.data();
    const std::int32_t* partner = neighbors_.partner.data();
    ContactHistory* history = neighbors_.history.data();
    const PairKinematics* kin = kinematics_.get();
    Vec3* const force = sums.force;
    Vec3* const torque = sums.torque;
    const std::int32_t first_sum = sums.first;
    // A branch-free filter collects the touching pairs (about 40 % of the list, in no
    // predictable pattern) into a batch that spans owners, and resets the histories of the
    // opened ones (rare); the kernel then runs over the batch W contacts at a time, and the
    // results are added in batch order, which is list order. (Batched per owner instead, the
    // W lanes were half empty: an owner has two touching pairs on average.) Every particle's
    // force gets the same additions in the same order as in a loop over the list, one pair
    // at a time.
    constexpr int kBatch = 64;
    std::int32_t batch_entry[kBatch], batch_owner[kBatch];
    int m = 0;
    PairGather<T> g;
    const auto run_batch = [&]() __attribute__((always_inline)) {  // (inlined: the AVX2 target applies)
        for (int q = 0; q < m; q += W) {
            const int count = std::min(W, m - q);
            for (int l = 0; l < W; ++l) {  // spare lanes repeat the last contact, unused
                const int b = q + std::min(l, count - 1);
                const PairKinematics& ki = kin[batch_owner[b]];
                const PairKinematics& kj = kin[partner[batch_entry[b]]];
                g.set(l, ki, kj, pair_table[ki.type * types + kj.type], history[batch_entry[b]]);
            }
            const ContactStateOf<T> s =
                pair_state<T>(g.vec(g.d), lanes::load<T>(g.radius_i), lanes::load<T>(g.radius_j),
                              lanes::load<T>(g.mass_i), lanes::load<T>(g.mass_j), g.vec(g.velocity_i),
                              g.vec(g.velocity_j), g.vec(g.omega_i), g.vec(g.omega_j));
            const KernelConstantsOf<T> kc{lanes::load<T>(g.constants[0]), lanes::load<T>(g.constants[1]),
                                          lanes::load<T>(g.constants[2]), lanes::load<T>(g.constants[3]),
                                          lanes::load<T>(g.constants[4]), lanes::load<T>(g.constants[5])};
            ContactHistoryOf<T> h{g.vec(g.shear), g.vec(g.rolling)};
            const ContactResponseOf<T> r =
                HertzHistoryContact<Rolling>::evaluate(kc, s, dt, settings_.rolling_parameters, h);
            for (int l = 0; l < count; ++l) {
                const std::int32_t k = batch_entry[q + l], i = batch_owner[q + l], j = partner[k];
                live[k] = 1;
                if (advance) history[k] = {lane_of(h.shear_displacement, l), lane_of(h.rolling_torque, l)};
                const Vec3 f = lane_of(r.force_i, l);
                force[i - first_sum] += f;
                force[j - first_sum] -= f;
                torque[i - first_sum] += lane_of(r.torque_i, l);
                torque[j - first_sum] += lane_of(r.torque_j, l);
            }
        }
        m = 0;
    };
    // The filter's partner reads go by index, which no hardware prefetcher follows, and the
    // histories are read sparsely (only the touching ones): both are prefetched a fixed number
    // of entries ahead. (Without it the first partner read took 14 % of the loop's samples.)
    constexpr std::int32_t kPrefetchAhead = 16;
    const std::int32_t last_entry = first[lane_begin_[lane + 1]] - 1;  // (read only if the lane has entries)
    for (std::int32_t i = lane_begin_[lane]; i < lane_begin_[lane + 1]; ++i) {
        const PairKinematics& ki = kin[i];
        const double xi = ki.position[0], yi = ki.position[1], zi = ki.position[2], ri = ki.radius;
        for (std::int32_t k = first[i]; k < first[i + 1]; ++k) {
            const std::int32_t k_ahead = std::min(k + kPrefetchAhead, last_entry);
            const char* ahead = reinterpret_cast<const char*>(&kin[partner[k_ahead]]);
            __builtin_prefetch(ahead);
            __builtin_prefetch(ahead + 64);  // (a record spans two cache lines)
            __builtin_prefetch(&history[k_ahead]);
            const PairKinematics& kj = kin[partner[k]];
            const double sum_r = ri + kj.radius;
            const double dx = xi - kj.position[0], dy = yi - kj.position[1], dz = zi - kj.position[2];
            const int touch = (dx * dx + dy * dy) + dz * dz < sum_r * sum_r;  // squaredNorm's order
            batch_entry[m] = k;
            batch_owner[m] = i;
            m += touch;
            // Contact open (rare): history reset; live[k] == 0: known to be zero. Evaluated without
            // a branch on touch, which is unpredictable.
            const int opened = (touch ^ 1) & live[k];
            if (opened && advance) {  // (a recomputation of stale forces leaves the history as it is)
                history[k] = ContactHistory{};
                live[k] = 0;
            }
            if (m == kBatch) run_batch();
        }
    }
    run_batch();
}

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

System::LaneSums System::lane_sums(int lane) {
    if (lane == 0) return {particles.force.data(), particles.torque.data(), 0};
    return {lane_force_[lane - 1].data(), lane_torque_[lane - 1].data(), lane_reach_begin_[lane]};
}

void System::prepare_forces() {
    const std::size_t n = particles.size();
    neighbors_.sync_live();
    size_kinematics(n);
    copy_kinematics_first_ = !kinematics_fresh_;
    kinematics_fresh_ = false;
    for (int lane = 0; lane < settings_.force_lanes; ++lane) lane_done_[lane].store(0, std::memory_order_relaxed);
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
#pragma omp for schedule(static, 1) nowait
    for (int lane = 0; lane < lanes; ++lane) {
        // Each lane zeroes its own sums, in parallel, over its reach (beyond lane 0's, the
        // wall pass zeroes particles.force, the totals).
        const LaneSums sums = lane_sums(lane);
        const std::int32_t from = lane_reach_begin_[lane] - sums.first, to = lane_reach_end_[lane] - sums.first;
        std::fill(sums.force + from, sums.force + to, Vec3::Zero());
        std::fill(sums.torque + from, sums.torque + to, Vec3::Zero());
        pair_forces_lane<Rolling>(lane, sums);
        lane_done_[lane].store(1, std::memory_order_release);
    }
    // A chunk of the wall pass is ready once the lanes that write its particles are done: a
    // thread done with its lane does those of its block that no running lane writes, then the
    // rest as their lanes finish. Waiting, it yields, as MPI ranks polling with
    // mpi_yield_when_idle do, rather than sleeping at a barrier: waking costs 30-50 us here
    // (measured, 2 threads, OMP_WAIT_POLICY=PASSIVE), and the 2-thread `perf` stretch ran 1.07x
    // faster so.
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

long long System::run_team(long long steps, bool governed) {
    using Clock = std::chrono::steady_clock;
    long long done = 0;
    bool rebuild_due = false, stop = false;
    std::atomic<bool> moved{false};
    auto step_start = Clock::now();
    auto step_ended = [&] {
        ++done;
        if (!governed) return;
        const auto now = Clock::now();
        governor_.step_took(std::chrono::duration<double>(now - step_start).count());
        step_start = now;
    };
    // The serial parts (hooks among them) run on thread 0. An exception there must not leave
    // the region (that would terminate the program): it ends the region and is rethrown after.
    std::exception_ptr failure;
    auto serially = [&](auto&& part) {
        try {
            part();
        } catch (...) {
            failure = std::current_exception();
            stop = true;
        }
    };
    auto end_step = [&] {
        finish_forces(true);
        step_ended();
    };
    auto threads_change = [&] { return governed && governor_.threads() != active_threads_; };
    const bool fuse = clumps.empty();
    bool drift_fused = false;  // the last force pass drifted the step after it too
    prepare_drift();
#pragma omp parallel num_threads(active_threads_)
    {
#pragma omp single
        team_barrier_.reset(omp_get_num_threads());
        const int t = omp_get_thread_num(), threads = omp_get_num_threads();
        if (drift_pass(t, threads)) moved.store(true, std::memory_order_relaxed);
        for (;;) {  // a drift is done (by drift_pass, or fused into the last force pass)
            team_barrier_.wait();
            if (t == 0)
                serially([&] {
                    if (drift_fused) end_step();
                    rebuild_due = finish_drift(moved.load(std::memory_order_relaxed)) || rebuild_pending_;
                    if (rebuild_due) return;
                    prepare_forces();
                    moved.store(false, std::memory_order_relaxed);
                    drift_fused = fuse && done + 1 < steps && !threads_change();
                    if (drift_fused) drift_hooks_before();
                });
            team_barrier_.wait();
            if (stop || rebuild_due) break;
            if (force_pass(true, drift_fused, t, threads)) moved.store(true, std::memory_order_relaxed);
            if (drift_fused) continue;
            team_barrier_.wait();
            if (t == 0)
                serially([&] {
                    end_step();
                    stop = done == steps || threads_change();
                    if (!stop) prepare_drift();
                });
            team_barrier_.wait();
            if (stop) break;
            if (drift_pass(t, threads)) moved.store(true, std::memory_order_relaxed);
        }
    }
    if (failure) std::rethrow_exception(failure);
    if (rebuild_due) {  // out of the region: the rebuild's passes have parallel regions of their own
        rebuild();
        compute_forces(true);
        step_ended();
    }
    return done;
}

void System::run(long long steps) {
    const bool governed = settings_.adapt_threads && settings_.threads > 1;
    for (long long s = 0; s < steps;) {
        if (governed && governor_.threads() != active_threads_) use_threads(governor_.threads());
        if (!rebuild_pending_ && forces_current_ && !omp_in_parallel()) {
            s += run_team(steps - s, governed);
            continue;
        }
        const auto start = std::chrono::steady_clock::now();
        step();
        ++s;
        if (governed) governor_.step_took(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    }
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

namespace {
void save_clumps(BinaryWriter& w, const RigidClumps& c) {
    w.value(static_cast<std::uint64_t>(c.shapes.size()));
    for (const ClumpShape& s : c.shapes) {
        w.vector(s.member_x);
        w.value(s.member_radius); w.value(s.aspect_ratio); w.value(s.inertia_per_mass); w.value(s.bounding_radius);
    }
    w.vector(c.position); w.vector(c.velocity); w.vector(c.angular_momentum); w.vector(c.angular_velocity);
    w.vector(c.force); w.vector(c.torque); w.vector(c.orientation); w.vector(c.axis); w.vector(c.inertia);
    w.vector(c.mass); w.vector(c.scale); w.vector(c.shape);
}

void load_clumps(BinaryReader& r, RigidClumps& c) {
    const auto shapes = r.value<std::uint64_t>();
    if (shapes > 1000000) throw std::runtime_error("checkpoint: corrupt clump shape count");
    c.shapes.assign(shapes, ClumpShape{});
    for (ClumpShape& s : c.shapes) {
        r.vector(s.member_x);
        r.value(s.member_radius); r.value(s.aspect_ratio); r.value(s.inertia_per_mass); r.value(s.bounding_radius);
    }
    r.vector(c.position); r.vector(c.velocity); r.vector(c.angular_momentum); r.vector(c.angular_velocity);
    r.vector(c.force); r.vector(c.torque); r.vector(c.orientation); r.vector(c.axis); r.vector(c.inertia);
    r.vector(c.mass); r.vector(c.scale); r.vector(c.shape);
}
}  // namespace

// Bumped whenever the layout below changes, so that a checkpoint of another build is refused
// by name instead of misread (2: rigid clumps; 3: per-particle half-skins, after the list).
// Format 2 is still read: its lists were built with one skin.
constexpr std::uint32_t kCheckpointFormat = 3;
constexpr std::uint32_t kOldestCheckpointFormat = 2;

void System::save(std::ostream& out) const {
    BinaryWriter w(out);
    w.tag("GSYS");
    w.value(kCheckpointFormat);
    w.value(step_);
    w.value(time_s_);
    w.value(rebuild_pending_);
    w.value(forces_current_);
    w.value(rng_.state());
    const ParticleStore& p = particles;
    w.tag("PART");
    w.value(p.next_id);
    w.vector(p.position); w.vector(p.velocity); w.vector(p.angular_velocity);
    w.vector(p.force); w.vector(p.torque); w.vector(p.radius); w.vector(p.mass);
    w.vector(p.inv_mass); w.vector(p.inv_inertia); w.vector(p.type); w.vector(p.id);
    w.vector(p.clump); w.vector(p.member);
    w.tag("CLMP");
    save_clumps(w, clumps);
    w.tag("NEIG");
    w.value(neighbors_.builds());
    w.vector(neighbors_.first); w.vector(neighbors_.partner); w.vector(neighbors_.history);
    w.vector(neighbors_.position_at_build); w.vector(neighbors_.ids_at_build);
    w.vector(neighbors_.half_skin);
    w.tag("WALL");
    std::vector<char> active;
    for (const auto& wall : walls_) active.push_back(wall->active());
    w.vector(active);
    w.vector(wall_contacts_.first); w.vector(wall_contacts_.candidate_wall);
    w.vector(wall_contacts_.candidate_primitive); w.vector(wall_contacts_.slots);
    w.vector(wall_contacts_.ids_at_build);
    w.vector(lane_begin_);
}

void System::load(std::istream& in) {
    BinaryReader r(in);
    r.tag("GSYS");
    const auto format = r.value<std::uint32_t>();
    if (format < kOldestCheckpointFormat || format > kCheckpointFormat)
        throw std::runtime_error("checkpoint: format " + std::to_string(format) + " was written by another build; this one reads formats " +
                                 std::to_string(kOldestCheckpointFormat) + " to " + std::to_string(kCheckpointFormat) +
                                 " (run the case again from the start)");
    r.value(step_);
    r.value(time_s_);
    r.value(rebuild_pending_);
    r.value(forces_current_);
    kinematics_fresh_ = false;  // the packed copy (not saved) is of the state before the load
    rng_.set_state(r.value<std::array<std::uint64_t, 4>>());
    ParticleStore& p = particles;
    r.tag("PART");
    r.value(p.next_id);
    r.vector(p.position); r.vector(p.velocity); r.vector(p.angular_velocity);
    r.vector(p.force); r.vector(p.torque); r.vector(p.radius); r.vector(p.mass);
    r.vector(p.inv_mass); r.vector(p.inv_inertia); r.vector(p.type); r.vector(p.id);
    r.vector(p.clump); r.vector(p.member);
    r.tag("CLMP");
    load_clumps(r, clumps);
    r.tag("NEIG");
    neighbors_.set_builds(r.value<long long>());
    r.vector(neighbors_.first); r.vector(neighbors_.partner); r.vector(neighbors_.history);
    r.vector(neighbors_.position_at_build); r.vector(neighbors_.ids_at_build);
    if (format >= 3) {
        r.vector(neighbors_.half_skin);
        if (neighbors_.half_skin.size() != neighbors_.position_at_build.size())
            throw std::runtime_error("checkpoint: corrupt neighbour list (half-skins)");
    } else {
        neighbors_.set_uniform_half_skins();
    }
    neighbors_.live.clear();  // recomputed from the histories by sync_live()
    r.tag("WALL");
    std::vector<char> active;
    r.vector(active);
    if (active.size() != walls_.size()) throw std::runtime_error("checkpoint: wall count differs from the set-up");
    for (std::size_t i = 0; i < walls_.size(); ++i) walls_[i]->set_active(active[i]);
    r.vector(wall_contacts_.first); r.vector(wall_contacts_.candidate_wall);
    r.vector(wall_contacts_.candidate_primitive); r.vector(wall_contacts_.slots);
    r.vector(wall_contacts_.ids_at_build);
    r.vector(lane_begin_);
    find_lane_reach();
    refresh_pair_table();
}

}  // namespace granary::dem
