#pragma once
// Independent jobs on a few threads (leave-one-out re-solves, per-camera solves) whose results
// do not depend on the thread count: job i writes only its own slot i, and the caller combines
// the slots in index order afterwards, exactly as a loop over i would.
#include <cstddef>
#include <functional>

namespace spancal {

// The threads to use for `jobs` independent jobs: `requested` (0: the hardware's concurrency),
// never more than there are jobs, at least 1.
int workerCount(int requested, std::size_t jobs);

// Calls fn(i) for every i in [0, n), on up to `threads` threads (the calling thread is one of
// them; threads <= 1 runs the plain loop). Every job runs even when another throws; afterwards
// the exception of the lowest-numbered job that threw is rethrown, so which error the caller
// sees does not depend on the scheduling either.
void parallelFor(std::size_t n, int threads, const std::function<void(std::size_t)>& fn);

}  // namespace spancal
