#pragma once
// A barrier for the threads of one parallel region that never puts a thread to sleep: a thread
// that arrives early polls and yields its core, as MPI ranks do with mpi_yield_when_idle. (An
// OpenMP barrier or region end under OMP_WAIT_POLICY=PASSIVE sleeps in the kernel, and waking
// a sleeping vCPU costs 30-50 us on a VM: at 2 threads and ~1.5 ms a step, two of them a step cost
// several per cent.) Yielding keeps the machine usable for others: a waiting thread gives way to
// any runnable one.
#include <atomic>
#include <thread>

namespace granary::dem {

class YieldingBarrier {
public:
    // Before the region (not while threads wait): `threads` meet at each wait().
    void reset(int threads) {
        threads_ = threads;
        arrived_.store(0, std::memory_order_relaxed);
    }

    // Returns once all `threads` have called it; what each wrote before is visible to all after.
    void wait() {
        const unsigned generation = generation_.load(std::memory_order_acquire);
        if (arrived_.fetch_add(1, std::memory_order_acq_rel) + 1 == threads_) {
            arrived_.store(0, std::memory_order_relaxed);
            generation_.fetch_add(1, std::memory_order_release);
            return;
        }
        while (generation_.load(std::memory_order_acquire) == generation) std::this_thread::yield();
    }

private:
    int threads_ = 1;
    alignas(64) std::atomic<int> arrived_{0};
    alignas(64) std::atomic<unsigned> generation_{0};
};

}  // namespace granary::dem
