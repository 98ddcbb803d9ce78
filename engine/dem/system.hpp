#pragma once
// A DEM system and its ordered step (velocity Verlet, fix nve/sphere order):
//   half kick -> drift -> hooks (outlet counting, insertion) -> rebuild if needed
//   -> pair forces -> wall forces + gravity -> half kick. Rigid clumps (rigid_clumps.hpp) take
//   their members' forces after the wall forces and move them in both kicks and the drift.
//
// Determinism: pair forces are accumulated in a fixed number of "force lanes" (contiguous
// blocks of owners, each summed in a fixed order, then added lane by lane), so results are
// bit-identical for any thread count with the same force_lanes. With more threads than lanes,
// each lane is summed by several threads in sub-segments folded back in the lane's order.
#include <atomic>
#include <cstdint>
#include <iosfwd>
#include <memory>
#include <utility>
#include <vector>

#include "dem/archive.hpp"
#include "dem/block_chunks.hpp"
#include "dem/contact_law.hpp"
#include "dem/huge_page_array.hpp"
#include "dem/material.hpp"
#include "dem/neighbor_list.hpp"
#include "dem/particles.hpp"
#include "dem/rigid_clumps.hpp"
#include "dem/rng.hpp"
#include "dem/thread_governor.hpp"
#include "dem/wall.hpp"
#include "dem/wall_contacts.hpp"
#include "dem/yielding_barrier.hpp"

namespace granary::dem {

struct SystemSettings {
    double time_step_s = 1e-5;
    Vec3 gravity_m_s2 = Vec3(0.0, 0.0, -9.81);
    double skin_m = 5e-4;      // neighbour skin of a particle at rest
    // Speed-adapted skins (NeighborList): a particle moving at v gets a half-skin of
    // v x skin_speed_time_s, within [skin_m / 2, skin_max_factor x skin_m / 2]. 0: one skin.
    double skin_speed_time_s = 0.0;
    double skin_max_factor = 1.0;
    RollingModel rolling = RollingModel::epsd2;
    RollingParameters rolling_parameters{};
    int threads = 1;           // at most this many OpenMP threads
    bool adapt_threads = true; // System::run drops to one thread while that is faster (ThreadGovernor)
    int force_lanes = 2;
};

class System;

// Scenario code plugs into the step through hooks (LAMMPS "fixes").
class StepHook {
public:
    virtual ~StepHook() = default;
    // Serial, before the drift.
    virtual void before_drift(System&) {}
    // Inside the parallel drift, right after particles [begin, end) moved (rigid-clump members
    // excepted: their clumps place them after the drift). Called concurrently for disjoint
    // ranges, so it may only write what belongs to those particles. A per-particle check
    // belongs here rather than in after_drift: a serial pass over every particle pulls the
    // records the other threads just wrote into one core's cache, and their next drift pays for it.
    virtual void after_drift_chunk(const System&, std::int64_t /*begin*/, std::int64_t /*end*/) {}
    // Serial, after the drift (and the clumps' placing of their members) and the clock's advance.
    virtual void after_drift(System&) {}
    // At each neighbour rebuild: set flags[i] to remove particle i (e.g. far below the outlet).
    virtual void select_removals(const System&, std::vector<char>& /*flags*/) {}
};

class System {
public:
    explicit System(const SystemSettings& s);

    ParticleStore particles;
    RigidClumps clumps;  // their member spheres are in `particles`
    MaterialTable materials;

    std::int64_t add_particle(const Vec3& x, const Vec3& v, double radius_m, int type);
    int add_clump_shape(ClumpShape s) { return clumps.add_shape(std::move(s)); }
    // A clump of clumps.shapes[shape] with volume-equivalent diameter `scale_m`, orientation q.
    std::int32_t add_clump(int shape, double scale_m, const Vec3& x, const Vec3& v, const Eigen::Quaterniond& q,
                           int type);
    int add_wall(std::unique_ptr<Wall> w);            // returns the wall index (stable)
    void set_wall_active(int wall, bool active);      // e.g. remove the stopper
    const Wall& wall(int i) const { return *walls_[i]; }
    int wall_count() const { return static_cast<int>(walls_.size()); }
    void add_hook(StepHook* h) { hooks_.push_back(h); }

    void step();
    void run(long long steps);

    double time() const { return time_s_; }
    long long step_count() const { return step_; }
    const SystemSettings& settings() const { return settings_; }
    void set_threads(int t);                          // the requested (maximum) count
    void set_adapt_threads(bool on) { settings_.adapt_threads = on; }
    int active_threads() const { return active_threads_; }
    const NeighborList& neighbors() const { return neighbors_; }
    long long rebuild_count() const { return neighbors_.builds(); }
    Rng& rng() { return rng_; }
    double kinetic_energy() const { return particles.kinetic_energy() + clumps.kinetic_energy(); }
    int contact_count() const;                        // pairs currently overlapping (members of one clump excepted)
    // Force lane `lane` (after a rebuild): its owners, and the particles whose sums it writes.
    struct LaneExtent {
        std::int32_t owners_begin, owners_end, reach_begin, reach_end;
    };
    // The sub-segments the lanes are cut into for the thread count in use (0: one lane a thread).
    int pair_force_segments() const { return active_threads_ > settings_.force_lanes ? static_cast<int>(segments_.size()) : 0; }
    LaneExtent lane_extent(int lane) const {
        return {lane_begin_.at(lane), lane_begin_.at(lane + 1), lane_reach_begin_.at(lane), lane_reach_end_.at(lane)};
    }

    // Whole dynamic state: particles, forces, histories, neighbour list, wall flags, RNG,
    // clock. Materials and wall geometry are set up again by the caller before load().
    void save(std::ostream& out) const;
    void load(std::istream& in);
    // The same, within a larger checkpoint (a scenario's own state follows).
    void transfer(Archive& ar);

private:
    void use_threads(int t);
    void rebuild();
    void refresh_pair_table();
    void split_lanes();  // lane_begin_, after a rebuild
    void find_lane_reach();
    // The particles thread t of `threads` does in every per-particle pass (drift, kinematics
    // copy, walls and kick), in chunks (BlockChunks): its lane's owners when each thread has one
    // lane, else an equal block. The same particles every pass and every step keep their records
    // in the cache of the core that wrote them (see block_chunks.hpp).
    std::pair<std::int64_t, std::int64_t> particle_block(int t, int threads) const;
    static constexpr std::int64_t kParticleChunk = 1024;
    BlockChunks particle_chunks_;          // cut at the blocks of active_threads_ threads:
    std::vector<std::int64_t> block_cuts_;  // (their boundaries)
    void reset_particle_chunks();
    std::unique_ptr<std::atomic<std::uint8_t>[]> lane_done_;  // per lane: its pair forces are in
    struct WallScratch {  // per thread, reused over its chunks
        std::vector<WallTouch> touches;
        std::vector<char> used;
    };
    void compute_forces(bool kick);  // kick: finish with the second half kick
    // Where a lane adds its pair forces: particle i's are force[i - first], torque[i - first].
    struct LaneSums {
        Vec3* force;
        Vec3* torque;
        std::int32_t first;
    };
    LaneSums lane_sums(int lane);
    struct OwnerRange {
        std::int32_t begin, end;
    };
    // More threads than lanes: each lane is cut into sub-segments of owners, one per thread,
    // summed in parallel. A sub-segment adds straight into the lane's sums those particles that
    // no earlier sub-segment of its lane names (first_segment); its contributions to the others
    // (a thin slab at each cut) are logged in list order, and folded onto the lane's sums in
    // sub-segment order once all are done: every particle then gets the same additions in the
    // same order as in one pass over the lane, so the bits do not depend on the thread count.
    struct LoggedSum {
        std::int32_t particle;
        Vec3 force, torque;
    };
    struct SegmentSums {
        int lane;
        OwnerRange owners;
        std::uint8_t segment;               // its index within its lane
        const std::uint8_t* first_segment;  // per particle of the lane's reach (indexed from reach_begin)
        std::int32_t reach_begin;
        std::vector<LoggedSum> log;
        [[gnu::always_inline]] void add(std::int32_t p, const Vec3& f, const Vec3& t, Vec3* force, Vec3* torque,
                                        std::int32_t first_sum) {
            if (first_segment[p - reach_begin] == segment) {
                force[p - first_sum] += f;
                torque[p - first_sum] += t;
            } else {
                log.push_back({p, f, t});
            }
        }
    };
    void pair_forces_of_lane(OwnerRange owners, LaneSums sums, SegmentSums* shared);  // for settings_.rolling
    template <class Rolling> void pair_forces_lane(OwnerRange owners, LaneSums sums, SegmentSums* shared);
    template <class Rolling> void pair_forces_lane_avx2(OwnerRange owners, LaneSums sums, SegmentSums* shared);
    template <class Rolling> void pair_forces_lane_avx512(OwnerRange owners, LaneSums sums, SegmentSums* shared);
    int kernel_lanes_ = 1;  // the pair kernel's width this step (kernel_lanes.hpp), set by prepare_forces
    template <class Rolling, class T, bool kShared>
    void pair_forces_lane_body(OwnerRange owners, LaneSums sums, SegmentSums* shared);
    // Sub-segments for `threads` threads (> force_lanes), cut after a rebuild or a change of
    // the thread count; empty while each thread has a lane at most.
    std::vector<SegmentSums> segments_;
    std::vector<std::vector<std::uint8_t>> first_segment_;  // per lane, over its reach
    std::vector<int> lane_segment_begin_;                   // lane l: segments_[begin[l] .. begin[l+1])
    int segments_cut_for_ = 0;                              // the thread count segments_ fit (0: none)
    std::unique_ptr<std::atomic<int>[]> lane_segments_left_, lane_segments_zeroed_;
    void cut_segments(int threads);
    void sum_segment(int s);  // sub-segment s, and the fold of its lane when it is the last done
    double owner_cost(std::int32_t i) const;  // the lanes' cost model (split_lanes)
    template <class Rolling>
    void wall_forces_gravity_and_kick(bool kick, std::int64_t begin, std::int64_t end, WallScratch& scratch);
    template <class Rolling>
    void add_wall_forces(std::int32_t i, std::vector<WallTouch>& touches, std::vector<char>& used);
    // The two passes of a step, each as a serial set-up, the part each thread of a parallel
    // region runs, and a serial wrap-up: run in a region of their own by compute_forces() and
    // kick_drift(), or by run_team() in one region for many steps.
    // With drift_next (run_team), the force pass goes on, chunk by chunk, with the next step's
    // half kick and drift (drift_chunk), while the chunk is in cache: returns as drift_pass.
    void prepare_forces();
    bool force_pass(bool kick, bool drift_next, int thread, int threads);
    template <class Rolling> bool force_pass(bool kick, bool drift_next, int thread, int threads);
    void finish_forces(bool kick);
    bool copy_kinematics_first_ = false;  // this force pass copies the kinematics itself
    void prepare_drift();                 // (and the hooks' before_drift)
    void drift_hooks_before();
    bool drift_pass(int thread, int threads);  // true: a particle it moved went beyond its skin
    bool drift_chunk(std::int64_t begin, std::int64_t end, bool lists_outgrown);  // (the same, for a chunk)
    bool finish_drift(bool moved);        // clumps, the clock, the hooks' after_drift: rebuild due?
    bool lists_outgrown() const;          // the particle count changed since the lists were built
    bool kick_drift();                    // half kick + drift + finish_drift, in a region of its own
    // Steps (on any thread count) in one parallel region whose threads meet at yielding
    // barriers (no sleeping vCPU to wake at each of a step's passes), until `steps` are done, a
    // step needs a rebuild (then finished out of the region: the rebuild's passes have regions
    // of their own), or the governor asks for another thread count. The same arithmetic in the
    // same order as step(), but a step's drift fused into the force pass before it (without
    // clumps, whose members are kicked after that pass): one pass over the particles a step,
    // two barriers.
    // Returns the steps done (>= 1).
    long long run_team(long long steps, bool governed);
    YieldingBarrier team_barrier_;

    SystemSettings settings_;
    std::vector<std::unique_ptr<Wall>> walls_;
    std::vector<StepHook*> hooks_;
    NeighborList neighbors_;
    WallContactList wall_contacts_;
    std::vector<std::int32_t> lane_begin_;
    // The particle range each lane writes (its owners and their partners, neighbours in the
    // cell order): only that much of its sums is zeroed and added (find_lane_reach()).
    std::vector<std::int32_t> lane_reach_begin_, lane_reach_end_;
    // The sums of lanes 1.., over their reach only (lane 0 adds into particles.force/torque).
    std::vector<std::vector<Vec3>> lane_force_, lane_torque_;
    std::vector<KernelConstants> pair_table_;  // type_count^2, refreshed at rebuilds
    // What the pair kernel reads of a partner, packed (two cache lines instead of six arrays):
    // copied from the particle arrays by the drift (or before a force computation that does
    // not follow one). Step hooks between the two only read the particles.
    struct PairKinematics {
        double position[3], radius, velocity[3], mass, angular_velocity[3];
        std::int32_t type, unused;
    };
    // Default-initialised (not zeroed): filled by the parallel copy. Released at rebuilds (peak
    // memory) and allocated again: hence huge pages.
    HugePageArray<PairKinematics> kinematics_;
    bool kinematics_fresh_ = false;  // written by kick_drift, nothing moved or re-sorted since
    void size_kinematics(std::size_t n) {
        if (n == kinematics_.size()) return;
        kinematics_ = HugePageArray<PairKinematics>(n);
        kinematics_fresh_ = false;
    }
    void copy_kinematics(std::size_t i) {
        PairKinematics& k = kinematics_[i];
        for (int c = 0; c < 3; ++c) {
            k.position[c] = particles.position[i][c];
            k.velocity[c] = particles.velocity[i][c];
            k.angular_velocity[c] = particles.angular_velocity[i][c];
        }
        k.radius = particles.radius[i];
        k.mass = particles.mass[i];
        k.type = particles.type[i];
    }
    Rng rng_;
    double time_s_ = 0.0;
    long long step_ = 0;
    bool rebuild_pending_ = true;
    bool forces_current_ = false;
    bool advance_histories_ = true;  // false while stale forces are recomputed (see step())
    ThreadGovernor governor_{1};
    int active_threads_ = 1;         // what the parallel loops use now (<= settings_.threads)
};

}  // namespace granary::dem
