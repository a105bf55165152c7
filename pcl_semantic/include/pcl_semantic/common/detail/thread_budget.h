#pragma once
/// \file thread_budget.h
/// How many threads a parallel region should take on a shared machine: the cores other
/// processes leave free (issue 26: with another process spinning on one of 2 cores, a 2-thread
/// region's barrier waits for the thread that lost its core, and a pair took 10x as long).

namespace pcl_semantic
{
/// Threads for a parallel region started now.
/// - `requested` > 0: exactly that many (an explicit setting, e.g. setNumberOfThreads(2)).
/// - `requested` == 0 (the default): OpenMP's (omp_get_max_threads), less the cores other
///   processes kept busy over the last interval, at least 1. Busy is measured, not guessed
///   from the load average (which lags by a minute): the machine's busy CPU time from
///   /proc/stat less this process's own (so its own spinning workers do not count), over
///   windows of at least 50 ms; other systems, or before the first window: OpenMP's.
/// Inside a parallel region: 1 (no nested regions).
int threadsToUse(int requested);

/// The rule on its own: `available` threads less the cores `others_busy` (cores' worth of CPU
/// time other processes used), rounded to the nearest core, at least 1.
int threadsLeftBy(double others_busy, int available);
} // namespace pcl_semantic
