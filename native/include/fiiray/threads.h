// The number of worker threads to use for a request of `threads` (0 or less: every core).
#pragma once
#include <algorithm>
#include <thread>

namespace fiiray {

inline int resolve_threads(int threads) {
    return threads > 0 ? threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

}  // namespace fiiray
