#include "Parallel.h"

#include <algorithm>
#include <atomic>
#include <thread>
#include <vector>

namespace osgRelief {
namespace detail {

int resolveThreads(int requested)
{
    if (requested > 0) return requested;
    return std::max(1u, std::thread::hardware_concurrency());
}

void parallelFor(int count, int threads, const std::function<void(int)>& body)
{
    threads = std::min(resolveThreads(threads), std::max(1, count));
    if (threads <= 1)
    {
        for (int i = 0; i < count; ++i) body(i);
        return;
    }
    // The caller claims item 0 before any worker starts, so whatever it reports from its own
    // thread (progress) is reported at least once mid-loop, however the workers are scheduled.
    std::atomic<int> next{1};
    auto worker = [&] {
        for (int i; (i = next.fetch_add(1)) < count;) body(i);
    };
    std::vector<std::thread> pool;
    for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
    body(0);
    worker();
    for (std::thread& t : pool) t.join();
}

}
}
