// core::HugePageAllocator (include/granmix/core/huge_pages.hpp): the event engine's per-particle
// arrays. Exact checks (no tolerances): alignment, the mapping lengths of the rounding rule, the
// contents through growth and copies, and on Linux that the kernel recorded the huge-page advice
// for the mapping (its VmFlags carry "hg"; whether it then finds free huge pages is up to it, so
// that is not asserted).
#include <gtest/gtest.h>

#include <cstdint>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/stat.h>
#include <vector>

#include "granmix/core/huge_pages.hpp"

using granmix::core::HugePageAllocator;
using granmix::core::kHugePageBytes;

namespace {
template <class T>
using Big = std::vector<T, HugePageAllocator<T>>;

struct alignas(64) Line {
  double v[8];
};

std::uintptr_t address(const void* p) { return reinterpret_cast<std::uintptr_t>(p); }

#if defined(__linux__)
/// The VmFlags line of the mapping of /proc/self/smaps that contains address a ("" if none).
std::string vm_flags_of(std::uintptr_t a) {
  std::ifstream in("/proc/self/smaps");
  std::string line;
  bool inside = false;
  while (std::getline(in, line)) {
    std::uintptr_t lo = 0, hi = 0;
    char dash = 0;
    std::istringstream head(line);
    if (head >> std::hex >> lo >> dash >> hi && dash == '-' && line.find(':') > line.find(' ')) {
      inside = a >= lo && a < hi;
      continue;
    }
    if (inside && line.rfind("VmFlags:", 0) == 0) return line;
  }
  return "";
}
#endif
}  // namespace

TEST(HugePages, LargeArraysAreAlignedToHugePages) {
  Big<double> a(3 * kHugePageBytes / sizeof(double) + 5, 1.5);
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  EXPECT_EQ(address(a.data()) % kHugePageBytes, 0u);
#endif
  for (double v : a) ASSERT_EQ(v, 1.5);
}

TEST(HugePages, SmallArraysKeepTheTypesAlignment) {
  Big<Line> a(3);
  EXPECT_EQ(address(a.data()) % alignof(Line), 0u);
  Big<char> b(100, 'x');
  EXPECT_EQ(std::string(b.begin(), b.end()), std::string(100, 'x'));
}

#if defined(__linux__) && defined(MADV_HUGEPAGE)
TEST(HugePages, MappingLengthRoundsUpOnlyWhereItCostsLittle) {
  using granmix::core::detail::huge_mapping_length;
  // 4 096 000 bytes (256 000 doubles): 4 MiB is 2.4 % more, within 1/16: whole huge pages
  EXPECT_EQ(huge_mapping_length(4096000), 2 * kHugePageBytes);
  // 2 MiB + 1 byte: the next whole huge page would add 100 %: page granularity instead
  const std::size_t page = static_cast<std::size_t>(sysconf(_SC_PAGESIZE));
  EXPECT_EQ(huge_mapping_length(kHugePageBytes + 1), kHugePageBytes + page);
  EXPECT_EQ(huge_mapping_length(kHugePageBytes), kHugePageBytes);
}

TEST(HugePages, KernelRecordsTheAdvice) {
  struct stat st {};
  if (stat("/sys/kernel/mm/transparent_hugepage", &st) != 0)
    GTEST_SKIP() << "this kernel has no transparent huge pages: the advice is refused, nothing else changes";
  Big<double> a(kHugePageBytes / sizeof(double) * 2, 0.0);
  const std::string flags = vm_flags_of(address(a.data()));
  ASSERT_FALSE(flags.empty()) << "no mapping of /proc/self/smaps holds the array";
  EXPECT_NE(flags.find(" hg"), std::string::npos) << flags;
}
#endif

TEST(HugePages, ContentsSurviveGrowthAndCopies) {
  // from below the huge-page size to above it (operator new -> mapping) and back by a copy
  Big<std::int32_t> a;
  const std::int32_t n = static_cast<std::int32_t>(3 * kHugePageBytes / sizeof(std::int32_t));
  for (std::int32_t i = 0; i < n; ++i) a.push_back(i * 7);
  Big<std::int32_t> b = a;
  b.resize(10);
  b.shrink_to_fit();
  for (std::int32_t i = 0; i < n; ++i) ASSERT_EQ(a[i], i * 7);
  for (std::int32_t i = 0; i < 10; ++i) ASSERT_EQ(b[i], i * 7);
  a = b;
  EXPECT_EQ(a.size(), 10u);
  EXPECT_EQ(a[9], 63);
}
