// The pair forces of one force lane: the lanes' split and reach (after a rebuild), and the
// lane kernel that sums a lane's contacts (scalar, AVX2 and AVX-512).
#include <algorithm>
#include <thread>

#include "dem/lane_split.hpp"
#include "dem/system.hpp"

namespace granary::dem {

// Lane boundaries balance the threads' whole steps: a lane's pairs, then (its owners being the
// thread's block) their walls, kick and drift. Each owner is costed from what the rebuild knows,
// in pair entries (the filter's unit): a touching pair (a history carried over) costs 5.4 more,
// the contact law; a particle with wall candidates 15; the per-particle passes 4 (fitted to
// per-thread timers of a discharging silo, whose upper lane holds more touching pairs and the
// lower the hopper walls: split by entries alone, one thread would wait for the other).
// The split depends on the state only: results stay the same for any thread count.
double System::owner_cost(std::int32_t i) const {
    const std::vector<std::int32_t>& first = neighbors_.first;
    const std::vector<std::uint8_t>& live = neighbors_.live;
    const std::vector<std::int32_t>& wall_first = wall_contacts_.first;
    constexpr double kTouchingPair = 5.4, kNearWall = 15.0, kParticlePasses = 4.0;
    std::int32_t touching = 0;
    for (std::int32_t k = first[i]; k < first[i + 1]; ++k) touching += live[k];
    return (first[i + 1] - first[i]) + kTouchingPair * touching + kNearWall * (wall_first[i + 1] > wall_first[i]) +
           kParticlePasses;
}

void System::split_lanes() {
    const std::int32_t n = static_cast<std::int32_t>(particles.size());
    lane_begin_ = split_evenly(n, settings_.force_lanes, [&](std::int32_t i) { return owner_cost(i); });
}

// A lane's sub-segments balance its owners' cost as the lanes do; the particles each one is
// the first of its lane to name are marked over the lane's reach.
void System::cut_segments(int threads) {
    const int lanes = settings_.force_lanes;
    const std::vector<std::int32_t>& first = neighbors_.first;
    const std::vector<std::int32_t>& partner = neighbors_.partner;
    segments_.clear();
    lane_segment_begin_.assign(1, 0);
    first_segment_.resize(lanes);
    constexpr int kMaxSegments = 255;  // (first_segment_ holds an index below it; 255: none)
    for (int lane = 0; lane < lanes; ++lane) {
        const int count = std::min(kMaxSegments - 1, threads / lanes + (lane < threads % lanes ? 1 : 0));
        const std::int32_t lo = lane_begin_[lane], hi = lane_begin_[lane + 1];
        const std::vector<std::int32_t> cuts =
            split_evenly(hi - lo, count, [&](std::int32_t i) { return owner_cost(lo + i); });
        const std::int32_t reach_begin = lane_reach_begin_[lane];
        std::vector<std::uint8_t>& marks = first_segment_[lane];
        marks.assign(lane_reach_end_[lane] - reach_begin, kMaxSegments);
        for (int s = 0; s < count; ++s) {
            const OwnerRange owners{lo + cuts[s], lo + cuts[s + 1]};
            const auto index = static_cast<std::uint8_t>(s);
            auto mark = [&](std::int32_t p) {
                std::uint8_t& m = marks[p - reach_begin];
                if (m == kMaxSegments) m = index;
            };
            for (std::int32_t i = owners.begin; i < owners.end; ++i) {
                mark(i);
                for (std::int32_t k = first[i]; k < first[i + 1]; ++k) mark(partner[k]);
            }
            segments_.push_back({lane, owners, index, marks.data(), reach_begin, {}});
        }
        lane_segment_begin_.push_back(static_cast<int>(segments_.size()));
    }
    segments_cut_for_ = threads;
}

void System::sum_segment(int s) {
    SegmentSums& seg = segments_[s];
    const int lane = seg.lane;
    const LaneSums sums = lane_sums(lane);
    const int count = lane_segment_begin_[lane + 1] - lane_segment_begin_[lane];
    // The lane's sums are zeroed over its reach, a slice by each of its sub-segments, before
    // any of them adds (they add across the slices).
    const std::int64_t from = lane_reach_begin_[lane], span = lane_reach_end_[lane] - from;
    const std::int64_t a = from + span * seg.segment / count - sums.first;
    const std::int64_t b = from + span * (seg.segment + 1) / count - sums.first;
    std::fill(sums.force + a, sums.force + b, Vec3::Zero());
    std::fill(sums.torque + a, sums.torque + b, Vec3::Zero());
    lane_segments_zeroed_[lane].fetch_add(1, std::memory_order_acq_rel);
    while (lane_segments_zeroed_[lane].load(std::memory_order_acquire) < count) std::this_thread::yield();
    seg.log.clear();
    pair_forces_of_lane(seg.owners, sums, &seg);
    if (lane_segments_left_[lane].fetch_sub(1, std::memory_order_acq_rel) != 1) return;
    // The last one done folds the logs, in sub-segment order.
    for (int t = lane_segment_begin_[lane]; t < lane_segment_begin_[lane + 1]; ++t)
        for (const LoggedSum& e : segments_[t].log) {
            sums.force[e.particle - sums.first] += e.force;
            sums.torque[e.particle - sums.first] += e.torque;
        }
    lane_done_[lane].store(1, std::memory_order_release);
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
    segments_cut_for_ = 0;  // cut again for the new lists
    lane_force_.resize(lanes - 1);
    lane_torque_.resize(lanes - 1);
    // (A checkpoint written before the first build has no lanes yet: the next step builds them.)
    const bool lists_built = lane_begin_.size() == static_cast<std::size_t>(lanes) + 1 &&
                             neighbors_.first.size() > static_cast<std::size_t>(lane_begin_.back());
    if (lists_built) {
#pragma omp parallel for schedule(static, 1) num_threads(active_threads_)
        for (int lane = 0; lane < lanes; ++lane) {
            std::int32_t lo = lane_begin_[lane], hi = lane_begin_[lane + 1];
            // (The lane's entries are fixed first: hi grows in the loop.)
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

// A pair contact seen from its owner i (per-owner values broadcast, T = double or a pack), with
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

}  // namespace

// The lane kernel is compiled three times: for the baseline x86-64, one contact at a time
// (T = double); with AVX2, four contacts per register (T = Pack4); and with AVX-512, eight
// (T = Pack8); the widest the CPU runs is chosen at run time (kernel_lanes.hpp). All do the same
// IEEE operations in the same order on each contact (no FMA: the engine is built with
// -ffp-contract=off, and target "avx2" has none to contract to) and sum the results in list
// order, so all give the same bits.
template <class Rolling>
void System::pair_forces_lane(OwnerRange owners, LaneSums sums, SegmentSums* shared) {
#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
    if (kernel_lanes_ == 8) return pair_forces_lane_avx512<Rolling>(owners, sums, shared);
    if (kernel_lanes_ == 4) return pair_forces_lane_avx2<Rolling>(owners, sums, shared);
#endif
    if (shared) return pair_forces_lane_body<Rolling, double, true>(owners, sums, shared);
    pair_forces_lane_body<Rolling, double, false>(owners, sums, nullptr);
}

#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
template <class Rolling>
__attribute__((target("avx2"))) void System::pair_forces_lane_avx2(OwnerRange owners, LaneSums sums, SegmentSums* shared) {
    if (shared) return pair_forces_lane_body<Rolling, lanes::Pack4, true>(owners, sums, shared);
    pair_forces_lane_body<Rolling, lanes::Pack4, false>(owners, sums, nullptr);
}
template <class Rolling>
__attribute__((target("avx512f,avx512dq"))) void System::pair_forces_lane_avx512(OwnerRange owners, LaneSums sums,
                                                                                SegmentSums* shared) {
    if (shared) return pair_forces_lane_body<Rolling, lanes::Pack8, true>(owners, sums, shared);
    pair_forces_lane_body<Rolling, lanes::Pack8, false>(owners, sums, nullptr);
}
#endif

namespace {
// Up to width<T> touching pairs, gathered lane by lane from the packed kinematics.
template <class T>
struct PairGather {
    static constexpr int W = lanes::width<T>;
    static constexpr std::size_t kAlign = sizeof(double) * W;  // a row per register, none split across cache lines
    alignas(kAlign) double d[3][W], radius_i[W], radius_j[W], mass_i[W], mass_j[W];
    alignas(kAlign) double velocity_i[3][W], velocity_j[3][W], omega_i[3][W], omega_j[3][W];
    alignas(kAlign) double shear[3][W], rolling[3][W];
    alignas(kAlign) double constants[6][W];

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
template <class P, class = std::enable_if_t<lanes::is_pack<P>>>
[[gnu::always_inline]] inline Vec3 lane_of(const lanes::Vec3Of<P>& v, int l) { return {v.x[l], v.y[l], v.z[l]}; }
}  // namespace

template <class Rolling, class T, bool kShared>
[[gnu::always_inline]] inline void System::pair_forces_lane_body(OwnerRange owners, LaneSums sums, SegmentSums* shared) {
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
    const auto run_batch = [&]() __attribute__((always_inline)) {  // (inlined: the AVX2 or AVX-512 target applies)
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
                if constexpr (kShared) {  // x - f is x + (-f), bit for bit
                    shared->add(i, f, lane_of(r.torque_i, l), force, torque, first_sum);
                    shared->add(j, -f, lane_of(r.torque_j, l), force, torque, first_sum);
                } else {
                    force[i - first_sum] += f;
                    force[j - first_sum] -= f;
                    torque[i - first_sum] += lane_of(r.torque_i, l);
                    torque[j - first_sum] += lane_of(r.torque_j, l);
                }
            }
        }
        m = 0;
    };
    // The filter's partner reads go by index, which no hardware prefetcher follows, and the
    // histories are read sparsely (only the touching ones): both are prefetched a fixed number
    // of entries ahead.
    constexpr std::int32_t kPrefetchAhead = 16;
    const std::int32_t last_entry = first[owners.end] - 1;  // (read only if the range has entries)
    for (std::int32_t i = owners.begin; i < owners.end; ++i) {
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

void System::pair_forces_of_lane(OwnerRange owners, LaneSums sums, SegmentSums* shared) {
    switch (settings_.rolling) {
        case RollingModel::none: return pair_forces_lane<NoRolling>(owners, sums, shared);
        case RollingModel::epsd2: return pair_forces_lane<Epsd2Rolling>(owners, sums, shared);
        case RollingModel::cdt: return pair_forces_lane<CdtRolling>(owners, sums, shared);
        case RollingModel::epsd: return pair_forces_lane<EpsdRolling>(owners, sums, shared);
    }
}

System::LaneSums System::lane_sums(int lane) {
    if (lane == 0) return {particles.force.data(), particles.torque.data(), 0};
    return {lane_force_[lane - 1].data(), lane_torque_[lane - 1].data(), lane_reach_begin_[lane]};
}

}  // namespace granary::dem
