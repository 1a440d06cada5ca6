// Runs a render's work on worker threads while the calling thread reports progress and relays
// cancellation: shared by the per-pixel render loop and the Metropolis chains.
#pragma once
#include <atomic>
#include <functional>
#include "fiiray/render.h"

namespace fiiray {

struct ParallelRun {
    std::atomic<bool> stop{false};
    const std::atomic<bool>* cancel = nullptr;
    // True once the work should end: an error, a cancel, or the progress callback said so.
    bool stopped() const {
        return stop.load(std::memory_order_relaxed) || (cancel && cancel->load(std::memory_order_relaxed));
    }
};

// Calls work(t) for t in [0, threads) on its own thread and waits for all of them. About every
// 100 ms, progress(fraction()) is called from this thread; returning false stops the run. The
// first exception of any thread or of the callback stops every thread and is rethrown here.
void run_parallel(ParallelRun& run, int threads, const std::function<void(int)>& work,
                  const std::function<double()>& fraction, const ProgressFn& progress);

}  // namespace fiiray
