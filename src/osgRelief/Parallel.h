// Internal to libosgRelief: a bounded parallel loop over std::thread, no global pool.
#ifndef OSGRELIEF_PARALLEL_H
#define OSGRELIEF_PARALLEL_H

#include <functional>

namespace osgRelief {
namespace detail {

/** Number of worker threads for `requested` (0 = all hardware threads). */
int resolveThreads(int requested);

/** Calls body(i) for i in [0, count) on `threads` threads, in chunks taken in order; the
 *  calling thread always runs body(0). */
void parallelFor(int count, int threads, const std::function<void(int)>& body);

}
}

#endif
