#pragma once
/// \file huge_pages.hpp
/// An allocator for the event engine's large per-particle arrays that asks Linux for transparent
/// huge pages (2 MiB). The engine reads those arrays at random places (the particle of each event,
/// its partner, their cells, the queue's bucket of each new key): with 4 KiB pages a run at
/// N = 256 000 (33 MB of arrays, ~8000 pages) misses the TLB on most of those reads.
///
/// Arrays of at least 2 MiB get their own mapping, aligned to 2 MiB and advised MADV_HUGEPAGE
/// (honoured where /sys/kernel/mm/transparent_hugepage/enabled is "always" or "madvise"; a hint
/// only: where the kernel declines, the pages are ordinary ones and nothing else changes). The
/// mapping is rounded up to whole huge pages only where that adds at most 1/16 of the array (an
/// array of 2.05 MB takes 2.10 MB); otherwise its tail past the last whole huge page stays in
/// 4 KiB pages, so resident memory is what the array uses. Smaller arrays, and other systems, use
/// operator new.
#include <cstddef>
#include <cstdint>
#include <new>

#if defined(__linux__)
#include <sys/mman.h>
#include <unistd.h>
#endif

namespace granmix::core {

/// Bytes of a transparent huge page (x86-64, and the usual arm64 configuration).
constexpr std::size_t kHugePageBytes = std::size_t(2) << 20;

namespace detail {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
/// Length of the mapping that holds `bytes` (see the file comment).
inline std::size_t huge_mapping_length(std::size_t bytes) {
  const std::size_t page = static_cast<std::size_t>(sysconf(_SC_PAGESIZE));
  const std::size_t whole = (bytes + kHugePageBytes - 1) / kHugePageBytes * kHugePageBytes;
  if (whole - bytes <= bytes / 16) return whole;
  return (bytes + page - 1) / page * page;
}
/// A mapping of huge_mapping_length(bytes) aligned to kHugePageBytes and advised MADV_HUGEPAGE.
inline void* map_huge(std::size_t bytes) {
  const std::size_t len = huge_mapping_length(bytes);
  void* raw = mmap(nullptr, len + kHugePageBytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (raw == MAP_FAILED) throw std::bad_alloc();
  const std::uintptr_t a = reinterpret_cast<std::uintptr_t>(raw);
  const std::uintptr_t al = (a + kHugePageBytes - 1) & ~(kHugePageBytes - 1);
  if (al > a) munmap(raw, al - a);  // the unaligned head and the tail past len: unmapped again
  const std::uintptr_t end = a + len + kHugePageBytes;
  if (end > al + len) munmap(reinterpret_cast<void*>(al + len), end - (al + len));
  madvise(reinterpret_cast<void*>(al), len, MADV_HUGEPAGE);  // a hint: a refusal leaves small pages
  return reinterpret_cast<void*>(al);
}
#endif
}  // namespace detail

/// std::allocator's interface; arrays of at least kHugePageBytes in huge-page mappings (Linux).
template <class T>
struct HugePageAllocator {
  using value_type = T;
  HugePageAllocator() = default;
  template <class U>
  HugePageAllocator(const HugePageAllocator<U>&) noexcept {}

  T* allocate(std::size_t n) {
    if (n > static_cast<std::size_t>(-1) / sizeof(T)) throw std::bad_alloc();
    const std::size_t bytes = n * sizeof(T);
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    if (bytes >= kHugePageBytes) return static_cast<T*>(detail::map_huge(bytes));
#endif
    return static_cast<T*>(::operator new(bytes, std::align_val_t(alignof(T))));
  }
  void deallocate(T* p, std::size_t n) noexcept {
    const std::size_t bytes = n * sizeof(T);
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    if (bytes >= kHugePageBytes) {
      munmap(p, detail::huge_mapping_length(bytes));
      return;
    }
#endif
    ::operator delete(p, std::align_val_t(alignof(T)));
  }
};
template <class T, class U>
bool operator==(const HugePageAllocator<T>&, const HugePageAllocator<U>&) noexcept { return true; }
template <class T, class U>
bool operator!=(const HugePageAllocator<T>&, const HugePageAllocator<U>&) noexcept { return false; }

}  // namespace granmix::core
