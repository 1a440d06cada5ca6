#include "fiiray/parallel_render.h"
#include <chrono>
#include <exception>
#include <future>
#include <mutex>
#include <vector>

namespace fiiray {

void run_parallel(ParallelRun& run, int threads, const std::function<void(int)>& work,
                  const std::function<double()>& fraction, const ProgressFn& progress) {
    std::mutex error_mutex;
    std::exception_ptr error;
    auto fail = [&](std::exception_ptr e) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = e;
        run.stop = true;
    };
    std::vector<std::future<void>> workers;
    for (int t = 0; t < threads; ++t) {
        workers.push_back(std::async(std::launch::async, [&, t] {
            try {
                work(t);
            } catch (...) {
                fail(std::current_exception());
            }
        }));
    }
    for (auto& w : workers) {
        while (w.wait_for(std::chrono::milliseconds(100)) != std::future_status::ready) {
            if (!progress || run.stopped()) continue;
            try {
                if (!progress(std::min(fraction(), 1.0))) run.stop = true;
            } catch (...) {
                fail(std::current_exception());
            }
        }
    }
    for (auto& w : workers) w.get();
    if (error) std::rethrow_exception(error);
}

}  // namespace fiiray
