#include <pcl_semantic/common/detail/thread_budget.h>

#include <omp.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <ctime>
#include <fstream>
#include <mutex>
#include <string>

namespace pcl_semantic
{
namespace
{
/// One reading: the wall clock, the machine's busy CPU time and this process's CPU time (s).
struct Sample
{
  double wall = 0, machine_busy = 0, own = 0;
  bool valid = false;
};

double
wallSeconds()
{
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

Sample
readSample()
{
  Sample s;
  std::ifstream stat("/proc/stat");
  std::string cpu;
  // cpu user nice system idle iowait irq softirq steal (USER_HZ ticks)
  double user = 0, nice = 0, system = 0, idle = 0, iowait = 0, irq = 0, softirq = 0, steal = 0;
  if (!(stat >> cpu >> user >> nice >> system >> idle >> iowait >> irq >> softirq >> steal) || cpu != "cpu")
    return s;
  static const double tick = 1.0 / 100.0; // USER_HZ: 100 on every Linux ABI
  s.machine_busy = (user + nice + system + irq + softirq + steal) * tick;
  timespec t{};
  if (clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t) != 0)
    return s;
  s.own = t.tv_sec + t.tv_nsec * 1e-9;
  s.wall = wallSeconds();
  s.valid = true;
  return s;
}

constexpr double kWindow = 0.05; // s: /proc/stat counts in 10 ms ticks
std::mutex sample_mutex;
Sample last_sample;                 // the start of the current window
std::atomic<double> others_busy{0}; // cores, over the last complete window
bool unreadable = false;            // no /proc/stat (not Linux): OpenMP's count
} // namespace

int
threadsLeftBy(double others, int available)
{
  const int busy = static_cast<int>(std::lround(std::max(0.0, others)));
  return std::max(1, available - busy);
}

int
threadsToUse(int requested)
{
  if (requested > 0)
    return requested;
  if (omp_in_parallel())
    return 1;
  const int available = omp_get_max_threads();
  if (available <= 1)
    return available;
  {
    // /proc/stat is read once per window, not per region (a read costs tens of µs; an ICP
    // iteration starts two regions).
    std::lock_guard<std::mutex> lock(sample_mutex);
    if (unreadable)
      return available;
    if (!last_sample.valid || wallSeconds() - last_sample.wall >= kWindow) {
      const Sample now = readSample();
      if (!now.valid) {
        unreadable = true;
        return available;
      }
      if (last_sample.valid) {
        const double others = (now.machine_busy - last_sample.machine_busy) - (now.own - last_sample.own);
        others_busy = others / (now.wall - last_sample.wall);
      }
      last_sample = now;
    }
  }
  return threadsLeftBy(others_busy.load(), available);
}
} // namespace pcl_semantic
