/// \file heap_meter.cpp
/// heap_meter.h: glibc's malloc with a count of live bytes. glibc's manual, "Replacing malloc":
/// a program may define malloc, free, calloc and realloc (and the aligned variants it uses);
/// these forward to glibc's own (__libc_*) and count malloc_usable_size of each block.
#include "heap_meter.h"

#include <atomic>

#if defined(__GLIBC__) && !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__)
#define PCL_SEMANTIC_HEAP_METER 1
#include <cerrno>
#include <malloc.h>

extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t count, std::size_t size);
void* __libc_realloc(void* block, std::size_t size);
void* __libc_memalign(std::size_t alignment, std::size_t size);
void* __libc_valloc(std::size_t size);
void* __libc_pvalloc(std::size_t size);
void __libc_free(void* block);
}
#endif

namespace
{
// Plain atomics, zero-initialised before any constructor runs (malloc is called that early).
std::atomic<long long> g_live{0};
std::atomic<long long> g_peak{0};

#ifdef PCL_SEMANTIC_HEAP_METER
void
count(long long bytes)
{
  const long long live = g_live.fetch_add(bytes, std::memory_order_relaxed) + bytes;
  long long peak = g_peak.load(std::memory_order_relaxed);
  while (live > peak && !g_peak.compare_exchange_weak(peak, live, std::memory_order_relaxed)) {
  }
}

void*
counted(void* block)
{
  if (block)
    count(static_cast<long long>(malloc_usable_size(block)));
  return block;
}
#endif
} // namespace

#ifdef PCL_SEMANTIC_HEAP_METER
extern "C" {
void*
malloc(std::size_t size)
{
  return counted(__libc_malloc(size));
}

void*
calloc(std::size_t count, std::size_t size)
{
  return counted(__libc_calloc(count, size));
}

void
free(void* block)
{
  if (block)
    count(-static_cast<long long>(malloc_usable_size(block)));
  __libc_free(block);
}

void*
realloc(void* block, std::size_t size)
{
  const long long before = block ? static_cast<long long>(malloc_usable_size(block)) : 0;
  void* moved = __libc_realloc(block, size);
  if (moved)
    count(static_cast<long long>(malloc_usable_size(moved)) - before);
  else if (block && size == 0)
    count(-before); // realloc(p, 0) freed p
  return moved;
}

void*
memalign(std::size_t alignment, std::size_t size)
{
  return counted(__libc_memalign(alignment, size));
}

void*
aligned_alloc(std::size_t alignment, std::size_t size)
{
  return counted(__libc_memalign(alignment, size));
}

int
posix_memalign(void** out, std::size_t alignment, std::size_t size)
{
  if (alignment % sizeof(void*) != 0 || (alignment & (alignment - 1)) != 0)
    return EINVAL;
  void* block = counted(__libc_memalign(alignment, size));
  if (!block)
    return ENOMEM;
  *out = block;
  return 0;
}

void*
valloc(std::size_t size)
{
  return counted(__libc_valloc(size));
}

void*
pvalloc(std::size_t size)
{
  return counted(__libc_pvalloc(size));
}
} // extern "C"
#endif

namespace pcl_semantic
{
namespace bench
{
namespace heap_meter
{
bool
available()
{
#ifdef PCL_SEMANTIC_HEAP_METER
  return true;
#else
  return false;
#endif
}

std::size_t
liveBytes()
{
  return static_cast<std::size_t>(g_live.load(std::memory_order_relaxed));
}

std::size_t
peakBytes()
{
  return static_cast<std::size_t>(g_peak.load(std::memory_order_relaxed));
}

void
resetPeak()
{
  g_peak.store(g_live.load(std::memory_order_relaxed), std::memory_order_relaxed);
}
} // namespace heap_meter
} // namespace bench
} // namespace pcl_semantic
