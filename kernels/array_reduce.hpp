#pragma once
/// \file array_reduce.hpp
/// Array-sum reductions written once for Kokkos 3.4 (volatile join) and 4.x (plain join):
/// derive a functor from ArraySum<Derived> (ArraySum<Derived, true>: slot 0 a max) and give it
/// `void contribute(int i, double* sums) const`.
#include <Kokkos_Core.hpp>

namespace granmix::kernels {

/// Particles per work item of the particle loops: 128 where the execution space runs on the host
/// (fewer reductions into memory, sums kept in registers), 1 on devices (one thread each).
template <class ExecSpace>
inline int host_chunk() {
  return Kokkos::SpaceAccessibility<Kokkos::HostSpace, typename ExecSpace::memory_space>::accessible ? 128 : 1;
}

/// MaxFirst: slot 0 is a max that keeps a NaN (init 0: for non-negative values such as |v|^2),
/// the other slots sums.
template <class Derived, bool MaxFirst = false>
struct ArraySum {
  using value_type = double[];
  unsigned value_count;

  explicit ArraySum(unsigned n) : value_count(n) {}

  KOKKOS_FORCEINLINE_FUNCTION void operator()(const int i, value_type sums) const {
    static_cast<const Derived*>(this)->contribute(i, sums);
  }
  KOKKOS_INLINE_FUNCTION void init(value_type sums) const {
    for (unsigned k = 0; k < value_count; ++k) sums[k] = 0.0;
  }
  KOKKOS_INLINE_FUNCTION void join(value_type dst, const value_type src) const { combine(dst, src); }
#if KOKKOS_VERSION < 40000
  KOKKOS_INLINE_FUNCTION void join(volatile value_type dst, const volatile value_type src) const { combine(dst, src); }
#endif

 private:
  template <class Dst, class Src>
  KOKKOS_INLINE_FUNCTION void combine(Dst* dst, Src* src) const {
    unsigned k = 0;
    if (MaxFirst) {
      dst[0] = (src[0] > dst[0] || src[0] != src[0]) ? src[0] : dst[0];
      k = 1;
    }
    for (; k < value_count; ++k) dst[k] += src[k];
  }
};

}  // namespace granmix::kernels
