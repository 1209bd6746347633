/// \file event_engine.cpp
/// The event-driven hard-sphere engine (design notes in include/granmix/engine/event.hpp).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "granmix/core/cpu.hpp"
#include "granmix/core/error.hpp"
#include "granmix/core/format.hpp"
#include "granmix/core/huge_pages.hpp"
#include "granmix/core/initial_state.hpp"
#include "granmix/core/interrupt.hpp"
#include "granmix/engine/event.hpp"
#include "granmix/engine/event_queue.hpp"
#include "granmix/physics/hard_sphere.hpp"
#include "granmix/theory/enskog.hpp"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define GRANMIX_EVENT_AVX512 1  // the AVX-512 pair-time loop, run where the CPU has it (engine.simd)
// GCC 12's AVX-512 headers set their "undefined" vectors from themselves, which -W(maybe-)uninitialized
// reports wherever the intrinsics inline (GCC bug 105593): not a finding about this code.
#if !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#pragma GCC diagnostic ignored "-Wuninitialized"
#endif
#include <immintrin.h>
#if !defined(__clang__)
#pragma GCC diagnostic pop
#endif
#endif

namespace granmix::engine {

namespace {
/// The per-particle arrays: read at random places, so backed by huge pages where large (see
/// core/huge_pages.hpp).
template <class T>
using BigVector = std::vector<T, core::HugePageAllocator<T>>;
constexpr double kPi = 3.14159265358979323846;
constexpr double kResortCpp = 10.0;  ///< re-sort the particles into cell order every 10 cpp (fast path)
/// The cell gather reads the first two list entries of every cell in passes of independent loads,
/// instead of three, for up to this many particles at up to this many per cell (N / M^3): there
/// everything is in cache, the third pass costs more than the rare walk of a longer list saves
/// (Poisson occupancy 0.4: 0.8 % of the cells hold three or more, 6 % two or more). In one process
/// (scripts/event_ab.sh HEAD, 2026-12-21), two entries everywhere against three: 1.049x at N = 256
/// (0.5 per cell), 1.050x and 1.081x at 2000, 1.045x at 8000 (0.41 per cell); but 1.010x at
/// 16 000 and 0.991-1.007x at 32 000, 0.937x at 256 000 (out of cache the walk's loads miss one
/// after another), and at size ratio 3 (0.75-0.91 per cell) 0.906x at 2000, 0.953x at 256, 0.881x
/// at 32 000. With these limits: 1.029x and 1.048x at 256, 1.057x at 1000, 1.043x and 1.049x at
/// 2000, 1.046x at 4000, 1.021x at 8000, and the three-entry systems as before.
constexpr std::int32_t kTwoEntriesMaxN = 8192;
constexpr double kTwoEntriesMaxFill = 0.55;
/// step() prefetches the next events' lines beyond what the next event reads first (the partner's
/// arrays, the queue nodes, the cell-row heads, the guessed event after it) only above this many
/// particles: below it the engine's arrays (130 B per particle) stay in the L2 cache, and the
/// prefetches are only instructions. In one process against prefetching at every size
/// (scripts/event_ab.sh HEAD, 2026-12-21): 1.047x at N = 256, 1.027x at 1000, 1.032-1.037x at
/// 2000, 1.025x at 256 with size ratio 3, 0.996x at 2000 with size ratio 3 (an A/A run there:
/// 0.991x), 1.008x at 4000; but 0.961x at 8000, where the arrays pass 1 MB.
constexpr std::int32_t kPrefetchNextMinN = 4096;
/// advance_to_cpp() checks for an interrupt every this many events (~1 s at 2-3e6 events per
/// second), in the reference mode every kInterruptCheckPairs / N events (each event there
/// predicts against all N particles). Counted in events, not collisions: a dilute gas takes up to
/// kMaxEventsPerCollision events per collision, and the reference mode at N = 1e5 ~1e5 pair times
/// per event, and with a check every 2^20 collisions both ignored SIGINT/SIGTERM for minutes (a
/// reference run at N = 1e5 for 10 minutes until a second SIGTERM ended it).
constexpr std::uint64_t kInterruptCheckEvents = std::uint64_t{1} << 21;
constexpr double kInterruptCheckPairs = 4194304.0;  // 2^22 pair searches (27 images each: ~0.5 s)
/// Rescale when the peculiar kinetic energy falls below this fraction of its target (velocities
/// then shrink by at most 4x between rescales: no precision is lost, times only stretch).
constexpr double kRescaleBelow = 1.0 / 16.0;
/// Relative flight (in sigma_ij) beyond which a predicted collision is predicted again nearer
/// (set_collision()), and the partner marking such an event.
constexpr double kFarRange = 32.0;
constexpr std::int32_t kRepredict = -2;
/// The clock is rebased to 0 (clock_base_ takes the offset) once the lightest species' rms
/// speed would have carried a particle this many sigma_min since the last rebase: an absolute
/// time t resolves a contact only to ~eps t g, so without rebasing a dilute gas (phi = 1e-9:
/// mean free time 1e8 sigma/v) met its pairs up to 1e-7 sigma off contact. 1e5: eps t g <~ 5e-11
/// sigma. Dense runs (1e6 mean free times between rebases) never reach it.
constexpr double kRebaseFlight = 1e5;
/// The most events per collision (estimated at start-up) the engine accepts: at ~1e6 events/s,
/// a minute and a half per collision (phi ~ 1e-13 at any N; phi = 1e-10 takes ~1e6).
constexpr double kMaxEventsPerCollision = 1e8;
using physics::kNever;

/// Kinematic state of one particle: position at its local time t, velocity, species and its
/// collision counter (for the invalidation of stale predictions). 64 bytes: one cache line.
struct alignas(64) Particle {
  double x, y, z, t;
  double vx, vy, vz;
  std::uint32_t counter;
  std::uint8_t sp;
  std::int8_t img[3];  ///< periodic image of the unwrapped position (|img| < 100: wrapped before)
};

/// A particle's predicted collision: its time (kNever for none), the partner (-1 for none) and the
/// partner's collision counter when it was predicted (a different counter now: stale). One
/// 16-byte record, so the event's check and the prediction's store touch one line, not three.
struct alignas(16) Prediction {
  double time;
  std::int32_t partner;
  std::uint32_t count;
};

/// Enskog collisions per particle per unit time at T_i = 1 (all species), and chi at contact.
double enskog_cpp_rate_T1(const core::Mixture& m, double n_total, double phi) {
  theory::MixtureParams p;
  p.mass = m.mass;
  p.diameter = m.diameter;
  p.fraction = m.fraction;
  const int s = m.species();
  p.alpha = Eigen::MatrixXd::Ones(s, s);
  p.phi = phi;
  const Eigen::MatrixXd chi = theory::chi_bmcsl(p);
  double rate = 0.0;
  for (int a = 0; a < s; ++a)
    for (int b = 0; b < s; ++b) {
      const double sab = m.sigma_ij(a, b);
      rate += m.fraction[a] * m.fraction[b] * n_total * chi(a, b) * sab * sab *
              std::sqrt(8.0 * kPi * (1.0 / m.mass[a] + 1.0 / m.mass[b]));
    }
  return rate;
}

#if defined(GRANMIX_EVENT_AVX512)
/// The candidate loop of EventEngine::Impl::best_of_candidates() eight candidates at a time with
/// AVX-512 (compiled for it here only, called only where core::cpu_has_avx512()): every lane does the
/// IEEE operations of pair_time_of() in its order (no FMA: AVX-512 F has it, but this file is
/// compiled with -ffp-contract=off, see sources.cmake), so each time is bitwise the one of the
/// SSE2 and scalar loops; the first candidate with the smallest time wins if it beats the best so
/// far, which resolves ties as the scalar loop does. Each
/// candidate's particle is one 64-byte line: eight lines are loaded and transposed (24 shuffles)
/// into x, y, z, t, vx, vy, vz and the word holding species and images. n must be a multiple of
/// 8 (the caller pads with i itself: kNever). sg: sigma of a.sp with each species (s of them).
__attribute__((target("avx512f,avx512dq"))) void best_of_eight_avx512(const Particle* p, const std::int32_t* cj,
                                                                      const std::uint8_t* cw, std::size_t n,
                                                                      const Particle& a, const double* sg, int s,
                                                                      double L, double& best, std::int32_t& bp) {
  const __m512d ax = _mm512_set1_pd(a.x), ay = _mm512_set1_pd(a.y), az = _mm512_set1_pd(a.z), at = _mm512_set1_pd(a.t);
  const __m512d avx = _mm512_set1_pd(a.vx), avy = _mm512_set1_pd(a.vy), avz = _mm512_set1_pd(a.vz);
  const __m512d Lv = _mm512_set1_pd(L), zero = _mm512_setzero_pd(), never = _mm512_set1_pd(kNever);
  const __m512i ix = _mm512_set1_epi64(a.img[0] - 1), iy = _mm512_set1_epi64(a.img[1] - 1),
                iz = _mm512_set1_epi64(a.img[2] - 1);
  const __m512i three = _mm512_set1_epi64(3), byte = _mm512_set1_epi64(0xff);
  // sigma by species: a permutation of a register holding the row (s <= 8), else a gather
  const __m512d sg_row = _mm512_maskz_loadu_pd(static_cast<__mmask8>(s >= 8 ? 0xff : (1u << s) - 1u), sg);
  const __m512i lo2 = _mm512_setr_epi64(0, 1, 8, 9, 4, 5, 12, 13), hi2 = _mm512_setr_epi64(2, 3, 10, 11, 6, 7, 14, 15);
  // per lane: the smallest time so far and its candidate position (the first on ties: only a
  // strictly smaller time replaces it); one reduction over the lanes at the end
  __m512d minv = never;
  __m512i minpos = _mm512_setzero_si512(), pos = _mm512_setr_epi64(0, 1, 2, 3, 4, 5, 6, 7);
  const __m512i eight = _mm512_set1_epi64(8);
  for (std::size_t k = 0; k < n; k += 8, pos = _mm512_add_epi64(pos, eight)) {
    __m512d r[8];
    for (int l = 0; l < 8; ++l) r[l] = _mm512_load_pd(&p[cj[k + l]].x);
    // 8 x 8 transpose: rows are particles [x y z t vx vy vz word], columns the fields
    const __m512d t0 = _mm512_unpacklo_pd(r[0], r[1]), t1 = _mm512_unpackhi_pd(r[0], r[1]);
    const __m512d t2 = _mm512_unpacklo_pd(r[2], r[3]), t3 = _mm512_unpackhi_pd(r[2], r[3]);
    const __m512d t4 = _mm512_unpacklo_pd(r[4], r[5]), t5 = _mm512_unpackhi_pd(r[4], r[5]);
    const __m512d t6 = _mm512_unpacklo_pd(r[6], r[7]), t7 = _mm512_unpackhi_pd(r[6], r[7]);
    const __m512d s0 = _mm512_permutex2var_pd(t0, lo2, t2), s1 = _mm512_permutex2var_pd(t0, hi2, t2);
    const __m512d s2 = _mm512_permutex2var_pd(t1, lo2, t3), s3 = _mm512_permutex2var_pd(t1, hi2, t3);
    const __m512d s4 = _mm512_permutex2var_pd(t4, lo2, t6), s5 = _mm512_permutex2var_pd(t4, hi2, t6);
    const __m512d s6 = _mm512_permutex2var_pd(t5, lo2, t7), s7 = _mm512_permutex2var_pd(t5, hi2, t7);
    const __m512d bx = _mm512_shuffle_f64x2(s0, s4, 0x44), bvx = _mm512_shuffle_f64x2(s0, s4, 0xEE);
    const __m512d bz = _mm512_shuffle_f64x2(s1, s5, 0x44), bvz = _mm512_shuffle_f64x2(s1, s5, 0xEE);
    const __m512d by = _mm512_shuffle_f64x2(s2, s6, 0x44), bvy = _mm512_shuffle_f64x2(s2, s6, 0xEE);
    const __m512d bt = _mm512_shuffle_f64x2(s3, s7, 0x44);
    const __m512i word = _mm512_castpd_si512(_mm512_shuffle_f64x2(s3, s7, 0xEE));
    // word: counter (bits 0-31), species (32-39), img[0..2] (40-47, 48-55, 56-63, signed)
    const __m512i sp = _mm512_and_si512(_mm512_srli_epi64(word, 32), byte);
    const __m512i w = _mm512_cvtepu8_epi64(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(cw + k)));
    const __m512i kxi = _mm512_add_epi64(ix, _mm512_sub_epi64(_mm512_and_si512(w, three),
                                                               _mm512_srai_epi64(_mm512_slli_epi64(word, 16), 56)));
    const __m512i kyi = _mm512_add_epi64(iy, _mm512_sub_epi64(_mm512_and_si512(_mm512_srli_epi64(w, 2), three),
                                                               _mm512_srai_epi64(_mm512_slli_epi64(word, 8), 56)));
    const __m512i kzi = _mm512_add_epi64(iz, _mm512_sub_epi64(_mm512_srli_epi64(w, 4), _mm512_srai_epi64(word, 56)));
    const __m512d kx = _mm512_mul_pd(_mm512_cvtepi64_pd(kxi), Lv);
    const __m512d ky = _mm512_mul_pd(_mm512_cvtepi64_pd(kyi), Lv);
    const __m512d kz = _mm512_mul_pd(_mm512_cvtepi64_pd(kzi), Lv);
    const __m512d tr = _mm512_max_pd(at, bt);
    const __m512d di = _mm512_sub_pd(tr, at), dj = _mm512_sub_pd(tr, bt);
    const __m512d rx = _mm512_sub_pd(_mm512_sub_pd(_mm512_add_pd(ax, _mm512_mul_pd(avx, di)),
                                                   _mm512_add_pd(bx, _mm512_mul_pd(bvx, dj))), kx);
    const __m512d ry = _mm512_sub_pd(_mm512_sub_pd(_mm512_add_pd(ay, _mm512_mul_pd(avy, di)),
                                                   _mm512_add_pd(by, _mm512_mul_pd(bvy, dj))), ky);
    const __m512d rz = _mm512_sub_pd(_mm512_sub_pd(_mm512_add_pd(az, _mm512_mul_pd(avz, di)),
                                                   _mm512_add_pd(bz, _mm512_mul_pd(bvz, dj))), kz);
    const __m512d vx = _mm512_sub_pd(avx, bvx), vy = _mm512_sub_pd(avy, bvy), vz = _mm512_sub_pd(avz, bvz);
    const __m512d sig = s <= 8 ? _mm512_permutexvar_pd(sp, sg_row) : _mm512_i64gather_pd(sp, sg, 8);
    const __m512d B = _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(rx, vx), _mm512_mul_pd(ry, vy)), _mm512_mul_pd(rz, vz));
    const __m512d C = _mm512_sub_pd(_mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(rx, rx), _mm512_mul_pd(ry, ry)),
                                                  _mm512_mul_pd(rz, rz)),
                                    _mm512_mul_pd(sig, sig));
    const __m512d A = _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(vx, vx), _mm512_mul_pd(vy, vy)), _mm512_mul_pd(vz, vz));
    const __m512d D = _mm512_sub_pd(_mm512_mul_pd(B, B), _mm512_mul_pd(A, C));
    const __m512d root = _mm512_sqrt_pd(_mm512_max_pd(D, zero));
    const __m512d hit = _mm512_div_pd(C, _mm512_add_pd(_mm512_sub_pd(zero, B), root));
    const __mmask8 overlapping = _mm512_cmp_pd_mask(C, zero, _CMP_LE_OQ);
    const __mmask8 valid = _mm512_cmp_pd_mask(B, zero, _CMP_LT_OQ) &
                           (overlapping | _mm512_cmp_pd_mask(D, zero, _CMP_GT_OQ));
    const __m512d dt = _mm512_mask_mov_pd(never, valid, _mm512_mask_mov_pd(hit, overlapping, zero));
    const __m512d tv = _mm512_min_pd(_mm512_add_pd(tr, dt), never);
    const __mmask8 better = _mm512_cmp_pd_mask(tv, minv, _CMP_LT_OQ);
    minv = _mm512_mask_mov_pd(minv, better, tv);
    minpos = _mm512_mask_mov_epi64(minpos, better, pos);
  }
  // the smallest time, at its first position: what the scalar loop's strict "<" keeps
  const double m = _mm512_reduce_min_pd(minv);
  if (m < best) {
    const __mmask8 at = _mm512_cmp_pd_mask(minv, _mm512_set1_pd(m), _CMP_EQ_OQ);
    best = m;
    bp = cj[_mm512_mask_reduce_min_epi64(at, minpos)];
  }
}
#endif

/// std::nearbyint(x) in the default rounding mode (to nearest, ties to even), bitwise, for
/// |x| < 2^51, without a libm call (baseline x86-64 has no rounding instruction): adding and
/// subtracting 1.5 x 2^52 rounds to an integer (exact IEEE arithmetic: no -ffast-math here).
inline double round_nearest(double x) {
  constexpr double kMagic = 6755399441055744.0;  // 1.5 x 2^52
  return (x + kMagic) - kMagic;
}
}  // namespace

class EventEngine::Impl {
 public:
  Impl(const core::Mixture& mixture, const core::EngineSettings& es, const core::RunSettings& rs,
       core::Snapshot init) {
    mixture.validate();
    s_ = mixture.species();
    if (s_ > 255) throw core::InputError("event engine: at most 255 species");
    N_ = static_cast<std::int32_t>(init.size());
    if (N_ < 2) throw core::InputError("event engine: at least 2 particles are required");
    L_ = init.L;
    if (!(L_ > 0.0)) throw core::InputError("event engine: box side must be > 0, got " + core::format_number(L_));
    mass_ = mixture.mass;
    sig_.resize(static_cast<std::size_t>(s_ * s_));
    far2_.resize(static_cast<std::size_t>(s_ * s_));
    alpha_ = mixture.alpha;
    double sigma_max = 0.0;
    for (int a = 0; a < s_; ++a) {
      sigma_max = std::max(sigma_max, mixture.diameter[a]);
      for (int b = 0; b < s_; ++b) {
        sig_[a * s_ + b] = mixture.sigma_ij(a, b);
        far2_[a * s_ + b] = std::pow(kFarRange * mixture.sigma_ij(a, b), 2);
      }
    }
    if (!(L_ > 2.0 * sigma_max))
      throw core::InputError("event engine: box side L = " + core::format_number(L_) + " must exceed 2 sigma_max = " +
                             core::format_number(2.0 * sigma_max));
    reference_ = es.reference;
    avx512_ = resolve_event_simd(es.simd) == "avx512";
    rescale_ = rs.rescale;
    tc_ = es.tc;
    if (!(tc_ >= 0.0) || !std::isfinite(tc_))
      throw core::InputError("engine.tc = " + core::format_number(tc_) + " is outside the allowed range [0, inf)");

    // particles
    const std::size_t Nz = static_cast<std::size_t>(N_);
    if (init.y.size() != Nz || init.z.size() != Nz || init.vx.size() != Nz || init.vy.size() != Nz ||
        init.vz.size() != Nz || init.species.size() != Nz)
      throw core::InputError("event engine: inconsistent initial state arrays");
    p_.resize(Nz);
    for (std::size_t i = 0; i < Nz; ++i)
      p_[i] = Particle{init.x[i], init.y[i], init.z[i], 0.0, init.vx[i], init.vy[i], init.vz[i], 0, 0, {0, 0, 0}};
    std::vector<std::int64_t> count(static_cast<std::size_t>(s_), 0);
    for (std::int32_t i = 0; i < N_; ++i) {
      const int a = init.species[i];
      if (a < 0 || a >= s_) throw core::InputError("event engine: species id out of range in the initial state");
      p_[i].sp = static_cast<std::uint8_t>(a);
      ++count[a];
      wrap_into_box(i);
    }
    Ni_ = count;
    init = core::Snapshot();  // release the initial state before the other arrays are allocated
    spatial_sort(sigma_max);
    pred_.assign(N_, Prediction{kNever, -1, 0});
    last_coll_.assign(N_, -std::numeric_limits<double>::infinity());

    // thermodynamic constants
    const double n = static_cast<double>(N_) / (L_ * L_ * L_);
    double vol = 0.0;
    for (int a = 0; a < s_; ++a) vol += static_cast<double>(count[a]) * kPi / 6.0 * std::pow(mixture.diameter[a], 3);
    const double phi = vol / (L_ * L_ * L_);
    if (!(phi < core::kPhiRandomClosePacking))
      throw core::InputError("event engine: initial state has phi = " + core::format_number(phi) + " >= 0.64");
    core::Mixture realised = mixture;
    for (int a = 0; a < s_; ++a) realised.fraction[a] = static_cast<double>(count[a]) / N_;
    rate1_ = enskog_cpp_rate_T1(realised, n, phi);
    const double sref = mixture.sigma_ref();
    nuH_coef_ = 16.0 * std::sqrt(kPi) / 5.0 * n * sref * sref / std::sqrt(mixture.mbar());
    virial_coef_ = nuH_coef_ / (6.0 * N_);  // nu_H / (6 N T) = virial_coef_ / sqrt(T)

    if (!reference_) choose_cells(realised, n);
    if (!reference_) {
      build_cells();
      resort_every_ = static_cast<std::uint64_t>(kResortCpp * 0.5 * N_) + 1;  // collisions
      next_resort_ = resort_every_;
    }

    queue_.assign(N_);  // keys set below; its links serve peculiar_kinetic_energy() as scratch till then
    KE_ = peculiar_kinetic_energy(nullptr);
    KE_target_ = KE_check_ = KE_;
    update_temperature();
    {
      double sigma_min = kNever, m_min = kNever;
      for (int a = 0; a < s_; ++a) {
        sigma_min = std::min(sigma_min, mixture.diameter[a]);
        m_min = std::min(m_min, mixture.mass[a]);
      }
      rebase_length_ = kRebaseFlight * sigma_min;
      far_time_.assign(static_cast<std::size_t>(s_ * s_), 0.0);
      m_min_ = m_min;
    }
    set_rebase_time();
    pair_coll_.assign(static_cast<std::size_t>(s_ * s_), 0);
    // The clock must advance by at least 1e-9 mean free times in every window of 2 N + 64
    // events (check_stall()). A sound gas passes with a wide margin: W events are W / e
    // collisions at e events per collision, 2 W / (e N) >= 4 / e mean free times per particle,
    // >= 4e-8 at the most events per collision the engine accepts (kMaxEventsPerCollision =
    // 1e8). The window was 100 N + 10^6 events, more than a small box's whole run: the default
    // scene with mixture.alpha12 = 1e-300 (N = 164) stood still from 5 cpp on and "ran" its
    // last 195 cpp, 16 000 collisions, at one instant, reporting a cooling rate of 2.6e-17. Then
    // 4 N + 1000, still longer than the stalled part of short runs and small boxes (a helper's
    // probe): the same scene over 20 cpp, and N = 23 at alpha = 0.1 with the TC model off, frozen
    // from 9 of its 100 cpp (~1050 collisions at one instant), both ended with status 0.
    stall_window_ = 2 * static_cast<std::uint64_t>(N_) + 64;

    // A gas so dilute that a particle would cross more than kMaxEventsPerCollision cells (or
    // pass as many reference-mode horizons) per collision cannot be run: refuse it here rather
    // than stall after 10^6 events (phi = 1e-30 at N = 20: ~1e19 per collision). Estimate: the
    // mean free path lambda = mean speed / Enskog rate, crossed at 1.5 / w crossings per unit
    // length (isotropic: <|v_x| + |v_y| + |v_z|> / |v|), horizons every ~L / 2.
    if (sqrtT_ > 0.0) {
      double vbar = 0.0;
      for (int a = 0; a < s_; ++a)
        vbar += realised.fraction[a] * std::sqrt(8.0 / (kPi * mixture.mass[a])) * sqrtT_;
      const double lambda = vbar / (rate1_ * sqrtT_);
      const double per_collision = lambda * (reference_ ? 2.0 / L_ : 1.5 / w_);
      if (per_collision > kMaxEventsPerCollision)
        throw core::InputError("mixture.phi = " + core::format_number(phi) + " is too dilute for the event engine in this box: about " +
                               core::format_number(per_collision) + " events (" + (reference_ ? "horizons" : "cell crossings") +
                               ") per collision (mean free path " + core::format_number(lambda) + ", " +
                               (reference_ ? "box " + core::format_number(L_) : "cells " + core::format_number(w_)) + " wide; at most " +
                               core::format_number(kMaxEventsPerCollision) + " are run, minutes per collision); raise mixture.phi");
    }

    // overlap check of the initial state, then the first predictions
    const double g = min_gap_over_sigma();
    if (g < -1e-9)
      throw core::InputError("event engine: the initial state overlaps (smallest gap " + core::format_number(g) + " sigma_ij)");
    check_events_ = reference_ ? static_cast<std::uint64_t>(std::max(64.0, kInterruptCheckPairs / N_)) : kInterruptCheckEvents;
    for (std::int32_t i = 0; i < N_; ++i) {
      predict_collision(i);
      // the reference mode's first predictions are N^2 pair times (1e10 at N = 1e5)
      if (reference_ && (i & 1023) == 1023 && core::interrupted()) core::throw_interrupted(0.0);
    }
    requeue_all();
  }

  // ---- configuration -----------------------------------------------------------------------
  void choose_cells(const core::Mixture& m, double n) {
    double smax = 0.0;
    for (int a = 0; a < s_; ++a) smax = std::max(smax, m.diameter[a]);
    theory::MixtureParams p;
    p.mass = m.mass; p.diameter = m.diameter; p.fraction = m.fraction;
    p.alpha = Eigen::MatrixXd::Ones(s_, s_);
    double vol = 0.0;
    for (int a = 0; a < s_; ++a) vol += m.fraction[a] * kPi / 6.0 * std::pow(m.diameter[a], 3);
    p.phi = n * vol;
    const Eigen::MatrixXd chi = theory::chi_bmcsl(p);
    double best = std::numeric_limits<double>::infinity();
    int bestM = 0;
    for (int k = 1; k <= 4; ++k) {
      // memory: at most 2 cells per particle, or 2.5 while the cell heads stay within 512 KB (about
      // an L2 cache): 2.5 lets the equal-size binary at phi = 0.2 take w just above sigma (43 cells
      // per side instead of 40 at N = 32 000: 6 % fewer instructions, 1.02-1.08x), but at N = 256 000
      // the larger head array cost more in misses than it saved (0.97x, median of 10 alternating
      // rounds). Wider cells than sigma_max / k are still correct.
      const double max_cells = std::max(2.0 * N_, std::min(2.5 * N_, 131072.0));
      const int Mmem = static_cast<int>(std::floor(std::cbrt(std::max(27.0, max_cells)) + 1e-9));
      // (the min in double: L / sigma of a dilute box exceeds an int)
      const int M = static_cast<int>(std::min(std::floor(L_ / (smax / k * (1.0 + 1e-9))), static_cast<double>(Mmem)));
      if (M < 3 || M > 32000) continue;
      const double w = L_ / M;
      std::vector<int> r(static_cast<std::size_t>(s_ * s_));
      int rmax = 0;
      for (int a = 0; a < s_; ++a)
        for (int b = 0; b < s_; ++b) {
          r[a * s_ + b] = static_cast<int>(std::ceil(m.sigma_ij(a, b) / w + 1e-9));
          rmax = std::max(rmax, r[a * s_ + b]);
        }
      if (M < 2 * rmax + 1) continue;
      // cost per unit time and particle (units: candidate-pair evaluations)
      double cost = 0.0;
      for (int a = 0; a < s_; ++a) {
        int ra = 0;
        double cand = 0.0, nu = 0.0, layer = 0.0;
        for (int b = 0; b < s_; ++b) ra = std::max(ra, r[a * s_ + b]);
        for (int b = 0; b < s_; ++b) {
          const double e = (2.0 * r[a * s_ + b] + 1.0) * w;
          cand += m.fraction[b] * n * e * e * e;
          const double sab = m.sigma_ij(a, b);
          nu += m.fraction[b] * n * chi(a, b) * sab * sab * std::sqrt(8.0 * kPi * (1.0 / m.mass[a] + 1.0 / m.mass[b]));
        }
        const double cells = std::pow(2.0 * ra + 1.0, 3);
        const double full = cand + 0.5 * cells;
        std::vector<int> distinct;
        for (int b = 0; b < s_; ++b)
          if (std::find(distinct.begin(), distinct.end(), r[a * s_ + b]) == distinct.end()) distinct.push_back(r[a * s_ + b]);
        for (int rr : distinct) layer += (2.0 * rr + 1.0) * (2.0 * rr + 1.0) * (0.5 + n * w * w * w);
        const double cross_rate = 3.0 * std::sqrt(2.0 / (kPi * m.mass[a])) / w;
        cost += m.fraction[a] * (nu * 2.5 * full + cross_rate * (15.0 + layer));
      }
      if (cost < best) {
        best = cost;
        bestM = M;
      }
    }
    if (bestM == 0) {  // box too small for a useful grid: the all-pairs path is exact there
      reference_ = true;
      return;
    }
    M_ = bestM;
    w_ = L_ / M_;
    range_ab_.assign(static_cast<std::size_t>(s_ * s_), 0);
    range_a_.assign(static_cast<std::size_t>(s_), 0);
    layers_.assign(static_cast<std::size_t>(s_), {});
    for (int a = 0; a < s_; ++a)
      for (int b = 0; b < s_; ++b) {
        const int r = static_cast<int>(std::ceil(m.sigma_ij(a, b) / w_ + 1e-9));
        range_ab_[a * s_ + b] = r;
        range_a_[a] = std::max(range_a_[a], r);
        if (std::find(layers_[a].begin(), layers_[a].end(), r) == layers_[a].end()) layers_[a].push_back(r);
      }
    build_stencils();
  }

  /// Neighbour-cell tables of the cube [-r, r]^3 and of its six face layers, for every range r
  /// in use (r <= kTableRange). Along each axis a cell is "interior" (at least r cells from both
  /// faces) or one of the r cells next to either face: 2r + 1 cases per axis, (2r + 1)^3 in all.
  /// Within a case the periodic wrap of every stencil cell is the same, so each case stores the
  /// linear offsets to the (wrapped) neighbour cells and their wrap codes: every cell, interior
  /// or at the box faces, finds its neighbours as c + offset with no wrap arithmetic.
  static constexpr int kTableRange = 2;
  struct Stencil {
    int K = 0;                        ///< cells per case
    std::vector<int> off;             ///< [case][k]: linear offset of the neighbour cell
    std::vector<std::uint8_t> code;   ///< [case][k]: its wrap code (see gather())
  };
  int axis_case(int c, int r) const { return c < r ? c : (c >= M_ - r ? c - (M_ - r) + r + 1 : r); }
  /// Appends, for every cell of the box [lo, hi] around cell c, its linear offset from c (after the
  /// periodic wrap) and its wrap code (see gather()).
  void append_box_cells(const int c[3], const int lo[3], const int hi[3], std::vector<int>& off,
                        std::vector<std::uint8_t>& code) const {
    const int self = (c[2] * M_ + c[1]) * M_ + c[0];
    for (int dz = lo[2]; dz <= hi[2]; ++dz)
      for (int dy = lo[1]; dy <= hi[1]; ++dy)
        for (int dx = lo[0]; dx <= hi[0]; ++dx) {
          const int d[3] = {dx, dy, dz};
          int nc[3], wc[3];
          for (int a = 0; a < 3; ++a) {
            nc[a] = c[a] + d[a];
            wc[a] = 1;
            if (nc[a] < 0) { nc[a] += M_; wc[a] = 0; } else if (nc[a] >= M_) { nc[a] -= M_; wc[a] = 2; }
          }
          off.push_back((nc[2] * M_ + nc[1]) * M_ + nc[0] - self);
          code.push_back(static_cast<std::uint8_t>(wc[0] | (wc[1] << 2) | (wc[2] << 4)));
        }
  }
  void build_stencils() {
    int rmax = 0;
    for (int r : range_a_) rmax = std::max(rmax, r);
    cube_.assign(static_cast<std::size_t>(rmax) + 1, {});
    face_.assign(static_cast<std::size_t>(rmax) + 1, {});
    auto table = [&](int r, const int lo[3], const int hi[3]) {
      Stencil st;
      st.K = (hi[0] - lo[0] + 1) * (hi[1] - lo[1] + 1) * (hi[2] - lo[2] + 1);
      const int Q = 2 * r + 1;
      auto rep = [&](int q) { return q < r ? q : (q == r ? r : M_ - r + (q - r - 1)); };  // a cell of case q
      for (int qz = 0; qz < Q; ++qz)
        for (int qy = 0; qy < Q; ++qy)
          for (int qx = 0; qx < Q; ++qx) {
            const int c[3] = {rep(qx), rep(qy), rep(qz)};
            append_box_cells(c, lo, hi, st.off, st.code);
          }
      return st;
    };
    for (int r = 1; r <= std::min(rmax, kTableRange); ++r) {
      const int lo[3] = {-r, -r, -r}, hi[3] = {r, r, r};
      cube_[r] = table(r, lo, hi);
      for (int d = 0; d < 3; ++d)
        for (int dir = 0; dir < 2; ++dir) {
          int flo[3] = {-r, -r, -r}, fhi[3] = {r, r, r};
          flo[d] = fhi[d] = dir ? r : -r;
          face_[r][2 * d + dir] = table(r, flo, fhi);
        }
    }
  }

  void build_cells() {
    const double cells = static_cast<double>(M_) * M_ * M_;
    two_entries_ = N_ <= kTwoEntriesMaxN && static_cast<double>(N_) <= kTwoEntriesMaxFill * cells;
    prefetch_next_ = N_ > kPrefetchNextMinN;
    head_.assign(static_cast<std::size_t>(M_) * M_ * M_, -1);
    next_.assign(static_cast<std::size_t>(N_) + 1, -1);  // next_[0] = -1 forever (the link of 'no particle')
    lc_.assign(static_cast<std::size_t>(3) * N_, 0);
    for (std::int32_t i = 0; i < N_; ++i) {
      const double p[3] = {p_[i].x, p_[i].y, p_[i].z};
      for (int d = 0; d < 3; ++d) {
        int c = static_cast<int>(std::floor(p[d] / w_));
        c = std::min(std::max(c, 0), M_ - 1);
        lc_[3 * i + d] = static_cast<std::int16_t>(c);
      }
      list_insert(i);
    }
  }

  int cell_of(std::int32_t i) const {
    return (lc_[3 * i + 2] * M_ + lc_[3 * i + 1]) * M_ + lc_[3 * i];
  }
  void list_insert(std::int32_t i) {
    const int c = cell_of(i);
    next_[i + 1] = head_[c];
    head_[c] = i;
  }
  /// Singly linked: cells hold ~1 particle, so the scan is short.
  void list_remove(std::int32_t i) {
    std::int32_t* link = &head_[cell_of(i)];
    while (*link != i) link = &next_[*link + 1];
    *link = next_[i + 1];
  }

  /// Permute the particles into the cell order of a grid of width >= sigma_max (the same in both
  /// modes, so the arithmetic stays identical); id_ keeps the caller's ids for output.
  void spatial_sort(double sigma_max) {
    const int G = static_cast<int>(std::max(1.0, std::min(std::floor(L_ / sigma_max), 1e6)));  // (keys: G^3 < 2^63)
    const double gw = L_ / G;
    std::vector<std::int64_t> key(static_cast<std::size_t>(N_));
    auto c = [&](double v) { return std::min(std::max(static_cast<int>(v / gw), 0), G - 1); };
    for (std::int32_t i = 0; i < N_; ++i)
      key[i] = (static_cast<std::int64_t>(c(p_[i].z)) * G + c(p_[i].y)) * G + c(p_[i].x);
    id_.resize(static_cast<std::size_t>(N_));
    for (std::int32_t i = 0; i < N_; ++i) id_[i] = i;
    std::stable_sort(id_.begin(), id_.end(), [&](std::int32_t a, std::int32_t b) { return key[a] < key[b]; });
    // in-place permutation p_new[i] = p_old[id_[i]] by following cycles (no second particle array)
    std::vector<bool> done(static_cast<std::size_t>(N_), false);
    for (std::int32_t start = 0; start < N_; ++start) {
      if (done[start]) continue;
      const Particle first = p_[start];
      std::int32_t i = start;
      for (;;) {
        done[i] = true;
        const std::int32_t src = id_[i];
        if (src == start) { p_[i] = first; break; }
        p_[i] = p_[src];
        i = src;
      }
    }
  }

  // ---- pair mathematics --------------------------------------------------------------------
  /// Absolute collision time of i with j's image shifted by (kx, ky, kz) L, from the pair state
  /// at t_ref = max(t_i, t_j) only (bitwise reproducible whoever asks and whenever).
  double pair_time(std::int32_t i, std::int32_t j, int kx, int ky, int kz) const {
    return pair_time_of(p_[i], p_[j], static_cast<double>(kx) * L_, static_cast<double>(ky) * L_,
                        static_cast<double>(kz) * L_, sig_[p_[i].sp * s_ + p_[j].sp]);
  }
  /// Reference mode: the earliest pair_time() of i and j over the 27 images k +- 1.
  double images_time(std::int32_t i, std::int32_t j, int kx0, int ky0, int kz0) const {
    double t = kNever;
    for (int kz = kz0 - 1; kz <= kz0 + 1; ++kz)
      for (int ky = ky0 - 1; ky <= ky0 + 1; ++ky)
        for (int kx = kx0 - 1; kx <= kx0 + 1; ++kx) t = std::min(t, pair_time(i, j, kx, ky, kz));
    return t;
  }
  /// The arithmetic of pair_time() (shared by the reference mode and the fast candidate loop, so
  /// both give bitwise the same time); kxL = kx L etc.
  static double pair_time_of(const Particle& a, const Particle& b, double kxL, double kyL, double kzL, double sigma) {
    const double tr = std::max(a.t, b.t);
    const double di = tr - a.t, dj = tr - b.t;
    const double rx = ((a.x + a.vx * di) - (b.x + b.vx * dj)) - kxL;
    const double ry = ((a.y + a.vy * di) - (b.y + b.vy * dj)) - kyL;
    const double rz = ((a.z + a.vz * di) - (b.z + b.vz * dj)) - kzL;
    const double dt = delay_no_branch(rx, ry, rz, a.vx - b.vx, a.vy - b.vy, a.vz - b.vz, sigma);
    return std::min(tr + dt, kNever);  // tr + kNever == kNever exactly (0 <= tr << ulp(kNever))
  }
  /// physics::collision_delay() (bitwise the same value) without data-dependent branches: with
  /// SSE2 the case selection is done with masks (compilers turn the portable selects of
  /// physics::collision_delay_branchless() back into branches around the sqrt and division).
  static double delay_no_branch(double rx, double ry, double rz, double vx, double vy, double vz, double sigma) {
#if defined(__SSE2__)
    const double b = rx * vx + ry * vy + rz * vz;
    const double c = rx * rx + ry * ry + rz * rz - sigma * sigma;
    const double a = vx * vx + vy * vy + vz * vz;
    const double disc = b * b - a * c;
    const __m128d zero = _mm_setzero_pd(), B = _mm_set_sd(b), C = _mm_set_sd(c), D = _mm_set_sd(disc);
    const __m128d root = _mm_sqrt_sd(zero, _mm_max_sd(D, zero));          // sqrt(max(disc, 0)), exact IEEE sqrt
    const __m128d hit = _mm_div_sd(C, _mm_add_sd(_mm_sub_sd(zero, B), root));  // c / (-b + root)
    const __m128d overlapping = _mm_cmple_sd(C, zero);
    const __m128d valid = _mm_and_pd(_mm_cmplt_sd(B, zero), _mm_or_pd(overlapping, _mm_cmpgt_sd(D, zero)));
    const __m128d dt = _mm_andnot_pd(overlapping, hit);                    // 0 when overlapping
    const __m128d never = _mm_set_sd(kNever);
    return _mm_cvtsd_f64(_mm_or_pd(_mm_and_pd(valid, dt), _mm_andnot_pd(valid, never)));
#else
    return physics::collision_delay_branchless(rx, ry, rz, vx, vy, vz, sigma);
#endif
  }

  /// Appends to the candidate buffer every particle in the cells at offsets [lo_d, hi_d] per
  /// dimension around i's cell (i itself included: see gather_cells()), with the periodic wrap of
  /// its cell packed into 6 bits
  /// ((wx+1) | (wy+1) << 2 | (wz+1) << 4). Gathering first and evaluating afterwards turns the
  /// pointer chase through the cell lists into independent loads of the particles. Ranges up to
  /// kTableRange read a neighbour-cell table (`st`, see build_stencils()); wider ones, which have
  /// none (st.K == 0), resolve the wrap of each cell here into a scratch table of the same form.
  void gather(std::int32_t i, int r, const Stencil& st, const int lo[3], const int hi[3]) {
    const int ci[3] = {lc_[3 * i], lc_[3 * i + 1], lc_[3 * i + 2]};
    const int self = (ci[2] * M_ + ci[1]) * M_ + ci[0];
    if (st.K > 0) {
      const int Q = 2 * r + 1;
      const std::size_t q =
          static_cast<std::size_t>((axis_case(ci[2], r) * Q + axis_case(ci[1], r)) * Q + axis_case(ci[0], r));
      gather_cells(self, st.off.data() + q * st.K, st.code.data() + q * st.K, st.K);
      return;
    }
    scratch_off_.clear();
    scratch_code_.clear();
    append_box_cells(ci, lo, hi, scratch_off_, scratch_code_);
    gather_cells(self, scratch_off_.data(), scratch_code_.data(), static_cast<int>(scratch_off_.size()));
  }

  /// The K cells at linear offsets off[k] from cell `self`, with wrap codes code[k]. Particle i
  /// itself may be among them: its pair time with itself is kNever (r = 0, v = 0: not approaching),
  /// so it is kept as a harmless candidate rather than tested for in every cell.
  void gather_cells(int self, const int* off, const std::uint8_t* code, int K) {
    if (two_entries_) gather_cells_e<2>(self, off, code, K);
    else gather_cells_e<3>(self, off, code, K);
  }
  /// gather_cells() reading the first E list entries of every cell in passes of independent loads
  /// (E = 2 or 3), the rest of a longer list by a walk. The candidates and their order are the
  /// same for both; see two_entries_ for which runs where.
  template <int E>
  void gather_cells_e(int self, const int* off, const std::uint8_t* code, int K) {
    static_assert(E == 2 || E == 3, "two or three list entries per pass");
    std::size_t n = ncand_;
    if (n + 3 * static_cast<std::size_t>(K) > cand_j_.size()) grow_candidates(n + 3 * static_cast<std::size_t>(K));
    std::int32_t* cj = cand_j_.data();
    std::uint8_t* cw = cand_w_.data();
    const std::int32_t* head = head_.data() + self;
    const std::int32_t* next = next_.data() + 1;
    // prefetch addresses in integer arithmetic: for an empty entry (-1) that is the line before
    // the array, which a prefetch may name (it cannot fault) but a pointer may not
    const std::uintptr_t p = reinterpret_cast<std::uintptr_t>(p_.data());
    auto line = [p](std::int32_t j) {
      return reinterpret_cast<const void*>(p + static_cast<std::uintptr_t>(static_cast<std::intptr_t>(j)) * sizeof(Particle));
    };
    // E passes over the cells, each a set of independent loads (so their misses overlap),
    // instead of one chain head -> next -> next per cell: the first E list entries of every
    // cell (next_[-1 + 1] = -1 makes the reads after an empty entry valid; cells hold ~0.5).
    constexpr int kChunk = 32;
    for (int k0 = 0; k0 < K; k0 += kChunk) {
      const int k1 = std::min(K, k0 + kChunk);
      std::int32_t e0[kChunk], e1[kChunk], e2[kChunk];
      for (int k = k0; k < k1; ++k) e0[k - k0] = head[off[k]];
      for (int k = k0; k < k1; ++k) {
        e1[k - k0] = next[e0[k - k0]];
        __builtin_prefetch(line(e0[k - k0]));  // the evaluation loads them: start the misses now
      }
      if (E == 3)  // (with E = 2 the second entries are not prefetched: small systems, in cache)
        for (int k = k0; k < k1; ++k) {
          e2[k - k0] = next[e1[k - k0]];
          __builtin_prefetch(line(e1[k - k0]));
        }
      for (int k = k0; k < k1; ++k) {
        const std::int32_t h0 = e0[k - k0], h1 = e1[k - k0], h2 = E == 3 ? e2[k - k0] : -1;
        const std::uint8_t w = code[k];
        cj[n] = h0; cw[n] = w;
        n += static_cast<std::uint32_t>(h0) >> 31 ^ 1u;
        cj[n] = h1; cw[n] = w;
        n += static_cast<std::uint32_t>(h1) >> 31 ^ 1u;
        if (E == 3) {
          cj[n] = h2; cw[n] = w;
          n += static_cast<std::uint32_t>(h2) >> 31 ^ 1u;
        }
        const std::int32_t last = E == 3 ? h2 : h1;  // the last entry read: more follow it?
        if (__builtin_expect(last >= 0, 0)) {
          for (std::int32_t j = next[last]; j >= 0; j = next[j]) {
            if (n + 1 + 3 * static_cast<std::size_t>(K) > cand_j_.size()) {
              grow_candidates(n + 1 + 3 * static_cast<std::size_t>(K));
              cj = cand_j_.data();
              cw = cand_w_.data();
            }
            cj[n] = j; cw[n] = w;
            ++n;
          }
        }
      }
    }
    ncand_ = n;
  }

  std::size_t grow_candidates(std::size_t need) {
    const std::size_t c = std::max(need, 2 * cand_j_.size() + 64);
    cand_j_.resize(c);
    cand_w_.resize(c);
    return c;
  }

  /// Earliest collision of i among the gathered candidates, improving on (best, bp); clears the buffer.
  /// With SSE2, two candidates at a time: the same IEEE operations in the same order as
  /// pair_time_of() in each lane (bitwise the same times), and the lanes are compared in candidate
  /// order, so ties resolve as in the scalar loop.
  void best_of_candidates(std::int32_t i, double& best, std::int32_t& bp) {
    if (avx512_) pad_candidates(i);
    best_in_range(i, 0, ncand_, best, bp);
    ncand_ = 0;
  }
  /// AVX-512 path: pads the buffer to a multiple of 8 with i itself (wrap code "no wrap": its pair
  /// time is kNever), eight entries written whatever the count (constant stores, no loop on it).
  void pad_candidates(std::int32_t i) {
    const std::size_t n8 = (ncand_ + 7) & ~static_cast<std::size_t>(7);
    if (ncand_ + 8 > cand_j_.size()) grow_candidates(ncand_ + 8);
    std::int32_t* cj = cand_j_.data() + ncand_;
    std::uint8_t* cw = cand_w_.data() + ncand_;
    for (int q = 0; q < 8; ++q) {
      cj[q] = i;
      cw[q] = 0x15;
    }
    ncand_ = n8;
  }
  /// best_of_candidates() over the buffer's entries [begin, end), which on the AVX-512 path must
  /// be a multiple of 8 (pad_candidates() after the range's gather).
  void best_in_range(std::int32_t i, std::size_t begin, std::size_t end, double& best, std::int32_t& bp) {
    const Particle a = p_[i];
    const double* sg = &sig_[static_cast<std::size_t>(a.sp) * s_];
    double b_t = best;
    std::int32_t b_j = bp;
    std::size_t k = begin;
#if defined(GRANMIX_EVENT_AVX512)
    if (avx512_) {
      best_of_eight_avx512(p_.data(), cand_j_.data() + begin, cand_w_.data() + begin, end - begin, a, sg, s_, L_,
                           best, bp);
      return;
    }
#endif
#if defined(__SSE2__)
    {
      const __m128d ax = _mm_set1_pd(a.x), ay = _mm_set1_pd(a.y), az = _mm_set1_pd(a.z), at = _mm_set1_pd(a.t);
      const __m128d avx = _mm_set1_pd(a.vx), avy = _mm_set1_pd(a.vy), avz = _mm_set1_pd(a.vz);
      const __m128d Lv = _mm_set1_pd(L_), zero = _mm_setzero_pd(), never = _mm_set1_pd(kNever);
      const int ix = a.img[0] - 1, iy = a.img[1] - 1, iz = a.img[2] - 1;
      for (; k + 2 <= end; k += 2) {
        const std::int32_t j0 = cand_j_[k], j1 = cand_j_[k + 1];
        const int w0 = cand_w_[k], w1 = cand_w_[k + 1];
        const Particle& b0 = p_[j0];
        const Particle& b1 = p_[j1];
        const __m128d kx = _mm_mul_pd(_mm_cvtepi32_pd(_mm_setr_epi32(ix + (w0 & 3) - b0.img[0], ix + (w1 & 3) - b1.img[0], 0, 0)), Lv);
        const __m128d ky = _mm_mul_pd(_mm_cvtepi32_pd(_mm_setr_epi32(iy + ((w0 >> 2) & 3) - b0.img[1], iy + ((w1 >> 2) & 3) - b1.img[1], 0, 0)), Lv);
        const __m128d kz = _mm_mul_pd(_mm_cvtepi32_pd(_mm_setr_epi32(iz + (w0 >> 4) - b0.img[2], iz + (w1 >> 4) - b1.img[2], 0, 0)), Lv);
        const __m128d bt = _mm_setr_pd(b0.t, b1.t);
        const __m128d tr = _mm_max_pd(at, bt);
        const __m128d di = _mm_sub_pd(tr, at), dj = _mm_sub_pd(tr, bt);
        const __m128d bvx = _mm_setr_pd(b0.vx, b1.vx), bvy = _mm_setr_pd(b0.vy, b1.vy), bvz = _mm_setr_pd(b0.vz, b1.vz);
        const __m128d rx = _mm_sub_pd(_mm_sub_pd(_mm_add_pd(ax, _mm_mul_pd(avx, di)),
                                                 _mm_add_pd(_mm_setr_pd(b0.x, b1.x), _mm_mul_pd(bvx, dj))), kx);
        const __m128d ry = _mm_sub_pd(_mm_sub_pd(_mm_add_pd(ay, _mm_mul_pd(avy, di)),
                                                 _mm_add_pd(_mm_setr_pd(b0.y, b1.y), _mm_mul_pd(bvy, dj))), ky);
        const __m128d rz = _mm_sub_pd(_mm_sub_pd(_mm_add_pd(az, _mm_mul_pd(avz, di)),
                                                 _mm_add_pd(_mm_setr_pd(b0.z, b1.z), _mm_mul_pd(bvz, dj))), kz);
        const __m128d vx = _mm_sub_pd(avx, bvx), vy = _mm_sub_pd(avy, bvy), vz = _mm_sub_pd(avz, bvz);
        const __m128d sig = _mm_setr_pd(sg[b0.sp], sg[b1.sp]);
        const __m128d B = _mm_add_pd(_mm_add_pd(_mm_mul_pd(rx, vx), _mm_mul_pd(ry, vy)), _mm_mul_pd(rz, vz));
        const __m128d C = _mm_sub_pd(_mm_add_pd(_mm_add_pd(_mm_mul_pd(rx, rx), _mm_mul_pd(ry, ry)), _mm_mul_pd(rz, rz)),
                                     _mm_mul_pd(sig, sig));
        const __m128d A = _mm_add_pd(_mm_add_pd(_mm_mul_pd(vx, vx), _mm_mul_pd(vy, vy)), _mm_mul_pd(vz, vz));
        const __m128d D = _mm_sub_pd(_mm_mul_pd(B, B), _mm_mul_pd(A, C));
        const __m128d root = _mm_sqrt_pd(_mm_max_pd(D, zero));
        const __m128d hit = _mm_div_pd(C, _mm_add_pd(_mm_sub_pd(zero, B), root));
        const __m128d overlapping = _mm_cmple_pd(C, zero);
        const __m128d valid = _mm_and_pd(_mm_cmplt_pd(B, zero), _mm_or_pd(overlapping, _mm_cmpgt_pd(D, zero)));
        const __m128d dt = _mm_or_pd(_mm_and_pd(valid, _mm_andnot_pd(overlapping, hit)), _mm_andnot_pd(valid, never));
        alignas(16) double t[2];
        _mm_store_pd(t, _mm_min_pd(_mm_add_pd(tr, dt), never));
        const bool better0 = t[0] < b_t;
        b_t = better0 ? t[0] : b_t;
        b_j = better0 ? j0 : b_j;
        const bool better1 = t[1] < b_t;
        b_t = better1 ? t[1] : b_t;
        b_j = better1 ? j1 : b_j;
      }
    }
#endif
    for (; k < end; ++k) {
      const std::int32_t j = cand_j_[k];
      const int w = cand_w_[k];
      const Particle& b = p_[j];
      const int kx = a.img[0] + (w & 3) - 1 - b.img[0];
      const int ky = a.img[1] + ((w >> 2) & 3) - 1 - b.img[1];
      const int kz = a.img[2] + (w >> 4) - 1 - b.img[2];
      const double t = pair_time_of(a, b, static_cast<double>(kx) * L_, static_cast<double>(ky) * L_,
                                    static_cast<double>(kz) * L_, sg[b.sp]);
      const bool better = t < b_t;
      b_t = better ? t : b_t;
      b_j = better ? j : b_j;
    }
    best = b_t;
    bp = b_j;
  }

  /// Loops over the candidates j of particle i in the cells at offsets [lo_d, hi_d] per dimension.
  template <class F>
  void for_cells(std::int32_t i, const int lo[3], const int hi[3], F&& f) const {
    const int ci[3] = {lc_[3 * i], lc_[3 * i + 1], lc_[3 * i + 2]};
    for (int dz = lo[2]; dz <= hi[2]; ++dz) {
      int cz = ci[2] + dz, wz = 0;
      if (cz < 0) { cz += M_; wz = -1; } else if (cz >= M_) { cz -= M_; wz = 1; }
      for (int dy = lo[1]; dy <= hi[1]; ++dy) {
        int cy = ci[1] + dy, wy = 0;
        if (cy < 0) { cy += M_; wy = -1; } else if (cy >= M_) { cy -= M_; wy = 1; }
        const int row = (cz * M_ + cy) * M_;
        for (int dx = lo[0]; dx <= hi[0]; ++dx) {
          int cx = ci[0] + dx, wx = 0;
          if (cx < 0) { cx += M_; wx = -1; } else if (cx >= M_) { cx -= M_; wx = 1; }
          for (std::int32_t j = head_[row + cx]; j >= 0; j = next_[j + 1]) {
            if (j == i) continue;
            f(j, p_[i].img[0] + wx - p_[j].img[0], p_[i].img[1] + wy - p_[j].img[1],
              p_[i].img[2] + wz - p_[j].img[2]);
          }
        }
      }
    }
  }

  /// Full prediction of i's best collision (all candidates).
  void predict_collision(std::int32_t i) {
    double best = kNever;
    std::int32_t bp = -1;
    if (reference_) {
      // The images k0 +- 1 of the nearest one at a time t_s hold every collision of the pair
      // while its relative displacement since t_s stays within L / 2 per axis (it is then within
      // L of the image k0, and sigma_ij < L / 2: the engine requires L > 2 sigma_max). So each
      // pair is searched around its nearest image at t_ref (as the fast path's arithmetic is,
      // from t_ref) and, where t_ref is behind the clock, also at t_s = now; a pair with no
      // collision by its horizon t_s + L / (2 |v_ij|) may still collide later through an image
      // further out (dilute or tiny boxes: relative flights of many L), so i is predicted afresh
      // at the earliest such horizon (an event with no partner). In dense boxes a particle
      // collides long before any horizon and the search is the plain 27 images.
      double horizon = kNever;
      for (std::int32_t j = 0; j < N_; ++j) {
        if (j == i) continue;
        const double tr = std::max(p_[i].t, p_[j].t);
        const double di = tr - p_[i].t, dj = tr - p_[j].t;
        const double rx = (p_[i].x + p_[i].vx * di) - (p_[j].x + p_[j].vx * dj);
        const double ry = (p_[i].y + p_[i].vy * di) - (p_[j].y + p_[j].vy * dj);
        const double rz = (p_[i].z + p_[i].vz * di) - (p_[j].z + p_[j].vz * dj);
        const double wx = p_[i].vx - p_[j].vx, wy = p_[i].vy - p_[j].vy, wz = p_[i].vz - p_[j].vz;
        const int k0x = static_cast<int>(std::nearbyint(rx / L_));
        const int k0y = static_cast<int>(std::nearbyint(ry / L_));
        const int k0z = static_cast<int>(std::nearbyint(rz / L_));
        double tj = images_time(i, j, k0x, k0y, k0z);
        const double ts = std::max(tr, now_);
        if (ts > tr) {
          const double ds = ts - tr;
          const int k1x = static_cast<int>(std::nearbyint((rx + wx * ds) / L_));
          const int k1y = static_cast<int>(std::nearbyint((ry + wy * ds) / L_));
          const int k1z = static_cast<int>(std::nearbyint((rz + wz * ds) / L_));
          if (k1x != k0x || k1y != k0y || k1z != k0z) tj = std::min(tj, images_time(i, j, k1x, k1y, k1z));
        }
        const double w = std::sqrt(wx * wx + wy * wy + wz * wz);
        const double hj = w > 0.0 ? ts + 0.5 * L_ / w : kNever;
        if (tj <= hj) {
          if (tj < best) { best = tj; bp = j; }
        } else {
          horizon = std::min(horizon, hj);
        }
      }
      if (horizon < best) {  // predict again there (step(): partner -1 at a finite time)
        pred_[i] = Prediction{horizon, -1, 0u};
        return;
      }
    } else {
      gather_full(i);
      best_of_candidates(i, best, bp);
    }
    set_collision(i, best, bp);
  }

  /// gather() of the whole cube of cells within i's largest pair range.
  void gather_full(std::int32_t i) {
    const int r = range_a_[p_[i].sp];
    const int lo[3] = {-r, -r, -r}, hi[3] = {r, r, r};
    gather(i, r, cube_[r], lo, hi);
  }

  /// predict_collision() of both partners of a collision, and i's event key, with both gathers
  /// first: the loads of j's candidates, which its gather starts (prefetches), overlap the
  /// evaluation of i's. Same candidates and arithmetic, so the same predictions as two calls of
  /// predict_collision(). In one process against those two calls (scripts/event_ab.sh HEAD):
  /// 1.101x and 1.105x at N = 32 000 (40 cpp; 1.077x over 100), 1.022x and 1.056x at 256 000,
  /// 1.076x at size ratio 3, 0.996-1.023x at N = 256 and 2000 (in cache: nothing to overlap).
  void predict_pair(std::int32_t i, std::int32_t j, double& key_i) {
    if (reference_) {
      predict_collision(i);
      key_i = event_key(i);
      queue_.prefetch_slot(key_i);
      predict_collision(j);
      return;
    }
    gather_full(i);
    if (avx512_) pad_candidates(i);
    const std::size_t split = ncand_;
    gather_full(j);
    if (avx512_) pad_candidates(j);
    const std::size_t end = ncand_;
    double bi = kNever, bj = kNever;
    std::int32_t pi = -1, pj = -1;
    best_in_range(i, 0, split, bi, pi);
    set_collision(i, bi, pi);
    key_i = event_key(i);
    queue_.prefetch_slot(key_i);  // a random bucket of the window: its load overlaps j's evaluation
    best_in_range(j, split, end, bj, pj);
    ncand_ = 0;
    set_collision(j, bj, pj);
  }

  /// set_collision()'s far check (kept out of line: it passes its cheap filter rarely).
  __attribute__((noinline, cold)) bool predicted_from_far(std::int32_t i, double t, std::int32_t j) {
    // A collision predicted from far (the pair more than kFarRange sigma_ij of relative flight
    // from contact at t_ref) carries the quadratic's round-off eps R^2 (R: that distance), which
    // in a dilute gas reaches 1e-2 sigma (phi = 1e-8: predictions from the last collisions,
    // a mean free path of 1e7 sigma back). It becomes an event that advances i and predicts
    // again when the pair is about half that range from contact (then R <= ~17 sigma_ij:
    // eps R^2 ~ 3e-14 sigma^2). Dense gases (free paths ~ sigma) never reach the range.
    // set_collision() calls this only for predictions at least far_time_ ahead
    // (set_rebase_time()), the time in which a pair at twice its rms relative speed flies
    // kFarRange sigma_ab: a pair faster than that and nearer in time is let through at up to
    // (g / 2 g_rms) x the range (6 g_rms, a 1e-7 tail: 96 sigma_ab, eps R^2 ~ 1e-12 sigma^2).
    // Of the predictions of a dense gas a few per cent come here, of a dilute one most.
    const double gx = p_[i].vx - p_[j].vx, gy = p_[i].vy - p_[j].vy, gz = p_[i].vz - p_[j].vz;
    const double g2 = gx * gx + gy * gy + gz * gz;
    const double ahead = t - std::max(p_[i].t, p_[j].t);
    const double f2 = far2_[p_[i].sp * s_ + p_[j].sp];
    if (g2 * ahead * ahead > f2) {
      pred_[i] = Prediction{std::max(t - 0.5 * std::sqrt(f2 / g2), now_), kRepredict, 0u};
      return true;
    }
    return false;
  }

  void set_collision(std::int32_t i, double t, std::int32_t j) {
    if (j >= 0 && t < now_) t = now_;  // never in the past (round-off)
    if (__builtin_expect(j >= 0 && t - std::max(p_[i].t, p_[j].t) > far_time_[p_[i].sp * s_ + p_[j].sp] && t < kNever, 0) &&
        predicted_from_far(i, t, j))
      return;
    pred_[i] = Prediction{j >= 0 ? t : kNever, j, j >= 0 ? p_[j].counter : 0u};
  }

  /// Next cell crossing of i: time (not clamped), dimension and direction.
  double crossing(std::int32_t i, int& dim, int& dir) const {
    // physics::slab_exit_delay() per axis without its branches on the sign of v (random, so every
    // other one was mispredicted), bitwise its values: the wall ahead (lo + w or lo), (wall - x) / v
    // clamped at 0, kNever for v = 0 (or NaN); the earliest axis wins, the first on ties. With
    // SSE2 the selects are masks (compilers turn the portable ones back into branches).
    const Particle& q = p_[i];
    const double p[3] = {q.x, q.y, q.z};
    const double v[3] = {q.vx, q.vy, q.vz};
    double best = kNever;
    int bd = -1;
    for (int d = 0; d < 3; ++d) {
      const double lo = static_cast<double>(lc_[3 * i + d] + M_ * q.img[d]) * w_;
      const double hi = lo + w_;
#if defined(__SSE2__)
      const __m128d V = _mm_set_sd(v[d]), zero = _mm_setzero_pd(), never = _mm_set_sd(kNever);
      const __m128d up = _mm_cmpgt_sd(V, zero), moving = _mm_or_pd(up, _mm_cmplt_sd(V, zero));
      const __m128d wall = _mm_or_pd(_mm_and_pd(up, _mm_set_sd(hi)), _mm_andnot_pd(up, _mm_set_sd(lo)));
      const __m128d dl0 = _mm_max_sd(_mm_div_sd(_mm_sub_sd(wall, _mm_set_sd(p[d])), V), zero);  // dl > 0 ? dl : 0
      const __m128d dl = _mm_or_pd(_mm_and_pd(moving, dl0), _mm_andnot_pd(moving, never));
      const __m128d t = _mm_add_sd(_mm_set_sd(q.t), dl);
      const __m128d B = _mm_set_sd(best);
      const __m128d better = _mm_and_pd(_mm_cmplt_sd(dl, never), _mm_cmplt_sd(t, B));
      best = _mm_cvtsd_f64(_mm_or_pd(_mm_and_pd(better, t), _mm_andnot_pd(better, B)));
      bd = (_mm_movemask_pd(better) & 1) ? d : bd;
#else
      const double dl = physics::slab_exit_delay(p[d], v[d], lo, hi);
      const bool better = dl < kNever && q.t + dl < best;
      best = better ? q.t + dl : best;
      bd = better ? d : bd;
#endif
    }
    dim = bd;
    dir = bd < 0 ? 0 : (v[bd] > 0.0 ? 1 : -1);
    return best;
  }

  double event_key(std::int32_t i) const {
    double t = pred_[i].time;
    if (!reference_) {
      int d, dir;
      const double tx = std::max(crossing(i, d, dir), now_);
      if (tx < t) t = tx;
    }
    return t;
  }

  // ---- queue -------------------------------------------------------------------------------
  /// Every particle's event key afresh, and the queue rebuilt from them.
  void requeue_all() {
    for (std::int32_t i = 0; i < N_; ++i) queue_.key_ref(i) = event_key(i);
    queue_.rebuild();
  }

  // ---- dynamics ----------------------------------------------------------------------------
  void advance_particle(std::int32_t i) {
    const double dt = now_ - p_[i].t;
    p_[i].x += p_[i].vx * dt;
    p_[i].y += p_[i].vy * dt;
    p_[i].z += p_[i].vz * dt;
    p_[i].t = now_;
  }

  /// Position into [0, L) (the reference mode and the initial state: no image count to keep).
  void wrap_into_box(std::int32_t i) {
    p_[i].x -= L_ * std::floor(p_[i].x / L_);
    p_[i].y -= L_ * std::floor(p_[i].y / L_);
    p_[i].z -= L_ * std::floor(p_[i].z / L_);
  }

  void step() {
    const std::int32_t i = queue_.top();
    now_ = queue_.key(i);
    ++events_;
    if (events_ - stall_events_ >= stall_window_) check_stall();
    const Prediction pi = pred_[i];
    if (pi.partner >= 0 && pi.time <= now_) {
      const std::int32_t j = pi.partner;
      if (pi.count != p_[j].counter) {  // stale: the partner has collided since
        predict_collision(i);
        queue_.update(i, event_key(i));
      } else {
        execute_collision(i, j);
      }
    } else if (pi.partner == kRepredict && pi.time <= now_) {
      // a collision predicted from far (set_collision()): i moves to now, so every pair of i has
      // t_ref = now, and its collisions are predicted again from there
      advance_particle(i);
      predict_collision(i);
      queue_.update(i, event_key(i));
    } else if (reference_) {
      // i's horizon (predict_collision()): predict afresh (each new horizon lies ahead of now).
      // A particle 100 box lengths out is first moved to now and wrapped into the box (no cells
      // here: its position alone maps it to images), as the fast path wraps at crossings.
      // kNever: nothing left for i (no pair in relative motion).
      if (pi.time < kNever) {
        if (std::max({std::abs(p_[i].x), std::abs(p_[i].y), std::abs(p_[i].z)}) > 100.0 * L_) {
          advance_particle(i);
          wrap_into_box(i);
        }
        predict_collision(i);
      }
      queue_.update(i, event_key(i));
    } else {
      cell_crossing(i);
    }
    // after any event: in a dilute gas thousands of crossings pass between two collisions
    if (__builtin_expect(now_ > rebase_at_, 0) && now_ < kNever) rebase_clock();  // (kNever: none left)
    // the next event's particle: start its (random, usually missing) loads now
    const std::int32_t k = queue_.top();
    prefetch_event_lines(k);
    if (!reference_ && prefetch_next_) {
      // the one after it (a guess: the second key of the bucket searched), so that the loads
      // below, one event later, find its lines (256 000 particles: 1.038-1.050x)
      const std::int32_t k2 = queue_.second_hint();
      if (k2 >= 0) prefetch_event_lines(k2);
      // and one level further: the partner's arrays and queue node, k's TC clock and queue node,
      // and the heads of the 9 rows of cells around k (its event predicts from them).
      // pred_[k].partner and k's cell are loads prefetched just now (or one event ago, where k was
      // the guess): only these prefetches wait for them (a further level, the partner's cell
      // rows, ran at 0.91x, and 0.96x prefetched at the collision itself). 256 000 particles:
      // 1.030-1.047x for the partner line and rows, 1.069x for the rest; 32 000 (in cache): 1.00x.
      const std::int32_t q = pred_[k].partner;
      if (q >= 0) {
        __builtin_prefetch(&p_[q]);
        __builtin_prefetch(&lc_[3 * static_cast<std::size_t>(q)]);
        __builtin_prefetch(&last_coll_[q]);
        __builtin_prefetch(&pred_[q]);
        queue_.prefetch(q);
      }
      __builtin_prefetch(&last_coll_[k]);
      queue_.prefetch(k);
      const int cx = lc_[3 * k], cy = lc_[3 * k + 1], cz = lc_[3 * k + 2];
      for (int dz = -1; dz <= 1; ++dz) {
        int z = cz + dz;
        z = z < 0 ? z + M_ : (z >= M_ ? z - M_ : z);
        for (int dy = -1; dy <= 1; ++dy) {
          int y = cy + dy;
          y = y < 0 ? y + M_ : (y >= M_ ? y - M_ : y);
          __builtin_prefetch(&head_[static_cast<std::size_t>((z * M_ + y) * M_ + cx)]);
        }
      }
    }
  }

  /// Start loading what particle k's event reads first: its line, partner, collision time,
  /// partner count and cell.
  void prefetch_event_lines(std::int32_t k) const {
    __builtin_prefetch(&p_[k]);
    __builtin_prefetch(&pred_[k]);
    __builtin_prefetch(&lc_[3 * static_cast<std::size_t>(k)]);
  }

  void cell_crossing(std::int32_t i) {
    int dim, dir;
    crossing(i, dim, dir);
    if (dim < 0) {  // at rest: no crossing, no collision predicted
      queue_.update(i, pred_[i].time);
      return;
    }
    list_remove(i);
    int c = lc_[3 * i + dim] + dir;
    if (c >= M_) { c = 0; ++p_[i].img[dim]; }
    else if (c < 0) { c = M_ - 1; --p_[i].img[dim]; }
    lc_[3 * i + dim] = static_cast<std::int16_t>(c);
    list_insert(i);
    // 100 box lengths out: wrap this particle back (x - k L with img - k leaves every pair's
    // separation, x_i - x_j - (img_i - img_j + wrap) L, as it was). Here, not at the next
    // collision: in a dilute box a particle crosses hundreds of boxes between two collisions of
    // the whole system, and its 8-bit image count must not overflow (at phi = 1e-7, N = 20 it
    // did, and the run "stalled" on crossings at a wrong wall).
    if (p_[i].img[dim] > 100 || p_[i].img[dim] < -100) {
      double& x = dim == 0 ? p_[i].x : (dim == 1 ? p_[i].y : p_[i].z);
      x -= static_cast<double>(p_[i].img[dim]) * L_;
      p_[i].img[dim] = 0;
    }
    // new neighbours: the face layer at distance r for each distinct pair range r of i's species
    double best = pred_[i].time;
    std::int32_t bp = pred_[i].partner;
    for (int r : layers_[p_[i].sp]) {
      int lo[3] = {-r, -r, -r}, hi[3] = {r, r, r};
      lo[dim] = hi[dim] = dir * r;
      gather(i, r, face_[r][2 * dim + (dir > 0 ? 1 : 0)], lo, hi);
    }
    best_of_candidates(i, best, bp);
    if (best < pred_[i].time) set_collision(i, best, bp);
    queue_.update(i, event_key(i));
  }

  void execute_collision(std::int32_t i, std::int32_t j) {
    tau_ += 0.5 * nuH_coef_ * sqrtT_ * (now_ - t_tau_);
    t_tau_ = now_;
    advance_particle(i);
    advance_particle(j);
    double rx = p_[i].x - p_[j].x, ry = p_[i].y - p_[j].y, rz = p_[i].z - p_[j].z;
    rx -= L_ * round_nearest(rx / L_);  // |rx| < 200 L: unwrapped positions are wrapped at 100 L
    ry -= L_ * round_nearest(ry / L_);
    rz -= L_ * round_nearest(rz / L_);
    const int a = p_[i].sp, b = p_[j].sp;
    double alpha = force_elastic_ ? 1.0 : alpha_[a * s_ + b];
    if (tc_abs_ > 0.0 && (now_ - last_coll_[i] < tc_abs_ || now_ - last_coll_[j] < tc_abs_)) {
      if (alpha < 1.0) ++tc_elastic_;
      alpha = 1.0;
    }
    const physics::CollisionResult res =
        physics::collide(rx, ry, rz, p_[i].vx - p_[j].vx, p_[i].vy - p_[j].vy, p_[i].vz - p_[j].vz, mass_[a], mass_[b], alpha);
    p_[i].vx += res.dvix; p_[i].vy += res.dviy; p_[i].vz += res.dviz;
    p_[j].vx += res.dvjx; p_[j].vy += res.dvjy; p_[j].vz += res.dvjz;
    KE_ -= res.dissipated;
    virial_ += sig_[a * s_ + b] * res.impulse * virial_coef_ / sqrtT_;  // Observables::virial (sqrtT_ > 0 here)
    last_coll_[i] = last_coll_[j] = now_;
    ++p_[i].counter;
    ++p_[j].counter;
    ++ncoll_;
    ++pair_coll_[std::min(a, b) * s_ + std::max(a, b)];
    if (log_on_) log_.push_back(CollisionRecord{std::min(id_[i], id_[j]), std::max(id_[i], id_[j]), clock_base_ + now_});
    double ki;
    predict_pair(i, j, ki);
    const double kj = event_key(j);
    queue_.prefetch_slot(kj);
    queue_.update(i, ki);
    queue_.update(j, kj);
    update_temperature();
    if (KE_ < kRescaleBelow * KE_check_) {
      if (rescale_)
        rescale_velocities();
      else
        refresh_kinetic_energy();
    }
  }

  /// Without rescaling: KE_ afresh from the velocities each time it has fallen 16-fold. It is kept
  /// by subtracting each collision's dissipation, whose round-off is relative to the energy at the
  /// start; after ~16 decades of cooling that was all that was left, T was floored at ~1e-16 of its
  /// start, and with it tau, the Enskog rate, the TC time and the far range: tau grew as 1/sqrt(T),
  /// collision_rate_over_enskog fell to 7e-5, the stall guard fired on a sound run ("less than 1e-9
  /// mean free times" at 317 cpp of alpha = 0.8) and at alpha = 0.5 the events per collision grew
  /// as 1/sqrt(T) (100 collisions per second at 450 cpp).
  /// The centre-of-mass velocity is removed at the same time (a Galilean boost: every pair's
  /// relative motion, and so every collision, is unchanged). It is the round-off remnant of the
  /// zero total momentum, ~1e-17 of the initial speeds; once the peculiar speeds fall below it
  /// (T ~ 1e-35 of the start, ~700 cpp at alpha = 0.8) the whole gas drifts across the cells faster
  /// than its particles meet, and the cell crossings per collision grew as 1/sqrt(T) (an unscaled
  /// run at alpha = 0.8 took 120 s to 925 cpp). Then every collision is predicted afresh, as at a
  /// rescale: N predictions per 16-fold cooling.
  __attribute__((noinline, cold)) void refresh_kinetic_energy() {
    synchronise();
    double V[3];
    (void)peculiar_kinetic_energy(V);
    for (std::int32_t i = 0; i < N_; ++i) {
      p_[i].vx -= V[0];
      p_[i].vy -= V[1];
      p_[i].vz -= V[2];
    }
    KE_ = peculiar_kinetic_energy(nullptr);
    KE_check_ = KE_;
    // Doubles end near 1e-308: speeds, times and the partial temperatures lose their range well
    // before (alpha = 0.5 reached T ~ 1e-300 of its start at ~3300 cpp and ended in "enskog:
    // T_i[0] = inf", status 1). Stop with the reason while every figure is still sound.
    if (!(KE_ > 1e-250 * KE_target_))
      throw core::RunError("event engine: without rescaling the temperature fell below 1e-250 of its start (ln T/T0 = " +
                           core::format_number(std::log(KE_ / KE_target_)) + "), near the end of double precision; " +
                           "run.rescale = true (the default) has no such limit");
    update_temperature();
    predict_all_afresh();
  }

  /// After the whole state changed at once (a rescale, a clock rebase, a fresh kinetic energy):
  /// the next rebase and far_time_ (before the predictions: far_time_ at the current temperature),
  /// every particle's collision predicted afresh, and the queue rebuilt.
  void predict_all_afresh() {
    set_rebase_time();
    for (std::int32_t i = 0; i < N_; ++i) predict_collision(i);
    requeue_all();
  }

  /// The next clock rebase, and far_time_ (set_collision()). Between two calls the temperature
  /// only falls (a rescale or rebase calls it again), so both stay on the safe side.
  void set_rebase_time() {
    const double v = std::sqrt(3.0 / m_min_) * sqrtT_;  // rms speed of the lightest species
    rebase_at_ = v > 0.0 ? now_ + rebase_length_ / v : kNever;
    const double T = sqrtT_ * sqrtT_;
    for (int a = 0; a < s_; ++a)
      for (int b = 0; b < s_; ++b) {
        const double g_rms = std::sqrt(3.0 * T * (1.0 / mass_[a] + 1.0 / mass_[b]));
        far_time_[a * s_ + b] = g_rms > 0.0 ? std::sqrt(far2_[a * s_ + b]) / (2.0 * g_rms) : 0.0;
      }
  }

  /// Every particle moved to now, all clocks shifted by -now (clock_base_ keeps the offset) and
  /// every collision predicted afresh (kRebaseFlight; N predictions, as at a rescale).
  __attribute__((noinline, cold)) void rebase_clock() {
    synchronise();
    predict_all_afresh();  // (the temperature, and so far_time_, is as before)
  }

  void update_temperature() {
    sqrtT_ = std::sqrt(std::max(KE_, 0.0) * 2.0 / (3.0 * N_));
    tc_abs_ = (tc_ > 0.0 && sqrtT_ > 0.0) ? tc_ / (rate1_ * sqrtT_) : 0.0;
  }

  /// Kinetic energy in the centre-of-mass frame, sum_i m_i |v_i - V|^2 / 2, and (if wanted) the
  /// centre-of-mass velocity V. Collisions conserve momentum, so they change only this part.
  /// Sums run in the caller's id order (not storage order, which the periodic re-sort changes),
  /// so the rescaling factor, and hence the dynamics, is bitwise the same in both modes. The id
  /// order is kept in the queue's links (no transient array): the caller rebuilds the queue after.
  double peculiar_kinetic_energy(double* V_out) {
    for (std::int32_t i = 0; i < N_; ++i) queue_.scratch(id_[i], 0) = i;
    double P[3] = {0, 0, 0}, M = 0;
    for (std::int32_t k = 0; k < N_; ++k) {
      const std::int32_t i = queue_.scratch(k, 0);
      const double m = mass_[p_[i].sp];
      P[0] += m * p_[i].vx; P[1] += m * p_[i].vy; P[2] += m * p_[i].vz;
      M += m;
    }
    const double V[3] = {P[0] / M, P[1] / M, P[2] / M};
    double ke = 0.0;
    for (std::int32_t k = 0; k < N_; ++k) {
      const std::int32_t i = queue_.scratch(k, 0);
      const double ux = p_[i].vx - V[0], uy = p_[i].vy - V[1], uz = p_[i].vz - V[2];
      ke += 0.5 * mass_[p_[i].sp] * (ux * ux + uy * uy + uz * uz);
    }
    if (V_out) { V_out[0] = V[0]; V_out[1] = V[1]; V_out[2] = V[2]; }
    return ke;
  }

  /// Renumber the particles into the current cell order (fast path only). Particles diffuse away
  /// from the initial spatial sort, and the candidate loops then read memory at random (~30 %
  /// slower per collision at N = 32 000 after 300 cpp); re-sorting every kResortCpp cpp keeps
  /// neighbours close in memory. Pure relabelling: event keys, times and counters move with the
  /// particles, so the event sequence is unchanged (the queue breaks exact ties by index, which
  /// a relabelling may reorder). Transient memory: one bit per particle (the permutation and its
  /// inverse live in the queue's links, which the rebuild at the end relinks anyway).
  void resort() {
    const std::size_t Nz = static_cast<std::size_t>(N_);
    // perm (new -> old) and its inverse in the queue's two link words (rebuilt at the end)
    std::size_t n = 0;
    for (std::size_t c = 0; c < head_.size(); ++c)
      for (std::int32_t j = head_[c]; j >= 0; j = next_[j + 1]) {
        if (n == Nz) throw core::RunError("event engine: cell lists hold a particle twice (internal error)");
        queue_.scratch(static_cast<std::int32_t>(n++), 1) = j;
      }
    if (n != Nz) throw core::RunError("event engine: cell lists lost a particle (internal error)");
    auto perm = [&](std::size_t k) { return static_cast<std::size_t>(queue_.scratch(static_cast<std::int32_t>(k), 1)); };
    for (std::size_t k = 0; k < Nz; ++k) queue_.scratch(static_cast<std::int32_t>(perm(k)), 0) = static_cast<std::int32_t>(k);
    for (std::size_t k = 0; k < Nz; ++k)
      if (pred_[k].partner >= 0) pred_[k].partner = queue_.scratch(pred_[k].partner, 0);
    // in-place permutation new[i] = old[perm[i]] of every per-particle array, following cycles
    std::vector<bool> done(Nz, false);
    auto move = [&](std::size_t dst, std::size_t src) {
      p_[dst] = p_[src];
      for (int d = 0; d < 3; ++d) lc_[3 * dst + d] = lc_[3 * src + d];
      id_[dst] = id_[src];
      pred_[dst] = pred_[src];
      last_coll_[dst] = last_coll_[src];
      queue_.key_ref(static_cast<std::int32_t>(dst)) = queue_.key(static_cast<std::int32_t>(src));
    };
    for (std::size_t start = 0; start < Nz; ++start) {
      if (done[start]) continue;
      const Particle fp = p_[start];
      const std::int16_t fl[3] = {lc_[3 * start], lc_[3 * start + 1], lc_[3 * start + 2]};
      const std::int32_t fid = id_[start];
      const Prediction fpred = pred_[start];
      const double flast = last_coll_[start];
      const double fkey = queue_.key(static_cast<std::int32_t>(start));
      std::size_t i = start;
      for (;;) {
        done[i] = true;
        const std::size_t src = perm(i);
        if (src == start) {
          p_[i] = fp;
          for (int d = 0; d < 3; ++d) lc_[3 * i + d] = fl[d];
          id_[i] = fid; pred_[i] = fpred; last_coll_[i] = flast;
          queue_.key_ref(static_cast<std::int32_t>(i)) = fkey;
          break;
        }
        move(i, src);
        i = src;
      }
    }
    queue_.rebuild();
    std::fill(head_.begin(), head_.end(), -1);
    for (std::int32_t k = N_; k-- > 0;) list_insert(k);  // lists in ascending index order
    next_resort_ = ncoll_ + resort_every_;
  }

  double exact_kinetic_energy() const {
    double ke = 0.0;
    for (std::int32_t i = 0; i < N_; ++i)
      ke += 0.5 * mass_[p_[i].sp] * (p_[i].vx * p_[i].vx + p_[i].vy * p_[i].vy + p_[i].vz * p_[i].vz);
    return ke;
  }

  /// Every particle to now and into the box, the time integrals (tau, unscaled time) flushed to
  /// now, and the clock restarted at 0 (rescales and rebase_clock()).
  void synchronise() {
    tau_ += 0.5 * nuH_coef_ * sqrtT_ * (now_ - t_tau_);
    t_unscaled_acc_ += std::exp(ln_scale_) * (now_ - t_at_scale_);
    const double T0 = now_;  // the clock restarts at 0, clock_base_ keeping the offset
    for (std::int32_t i = 0; i < N_; ++i) {
      advance_particle(i);
      const double kx = std::floor(p_[i].x / L_), ky = std::floor(p_[i].y / L_), kz = std::floor(p_[i].z / L_);
      p_[i].x -= kx * L_;
      p_[i].y -= ky * L_;
      p_[i].z -= kz * L_;
      if (!reference_) {
        p_[i].img[0] = static_cast<std::int8_t>(p_[i].img[0] - static_cast<int>(kx));
        p_[i].img[1] = static_cast<std::int8_t>(p_[i].img[1] - static_cast<int>(ky));
        p_[i].img[2] = static_cast<std::int8_t>(p_[i].img[2] - static_cast<int>(kz));
      }
      p_[i].t = 0.0;
      if (std::isfinite(last_coll_[i])) last_coll_[i] -= T0;
    }
    clock_base_ += T0;
    now_ = 0.0;
    t_tau_ = 0.0;
    t_at_scale_ = 0.0;
    stall_time_ -= T0;
  }

  /// Rescale the peculiar velocities about the centre-of-mass velocity V: v -> V + f (v - V).
  /// Rescaling about zero (v -> f v) would multiply the total momentum by f at every rescale: its
  /// round-off remnant (~1e-16 relative) then grows like sqrt(T0 / T_unscaled), e.g. by e^40 over
  /// 800 cpp at alpha = 0.8, until the centre-of-mass motion holds all the kinetic energy, the
  /// rescaling (triggered by the total energy) stops, and the peculiar motion collapses (the stall
  /// "clock advanced 0" of a 258-particle run at ~840 cpp). About V the momentum is conserved.
  void rescale_velocities() {
    synchronise();
    double V[3];
    const double ke = peculiar_kinetic_energy(V);
    if (!(ke > 0.0)) throw core::RunError("event engine: kinetic energy is zero, cannot rescale");
    const double f = std::sqrt(KE_target_ / ke);
    for (std::int32_t i = 0; i < N_; ++i) {
      p_[i].vx = V[0] + f * (p_[i].vx - V[0]);
      p_[i].vy = V[1] + f * (p_[i].vy - V[1]);
      p_[i].vz = V[2] + f * (p_[i].vz - V[2]);
    }
    KE_ = peculiar_kinetic_energy(nullptr);
    ln_scale_ += std::log(f);
    // Pending collisions are predicted afresh from the synchronised, rescaled state rather than
    // mapped (t -> now + (t - now) / f): the mapped value differs from a fresh prediction by
    // round-off, and the fast path re-predicts some pairs (at cell crossings) but not others, so
    // mapping made the two modes part after a few thousand collisions. Fresh predictions keep
    // the fast path and the reference bitwise together; cost: N predictions per rescale.
    update_temperature();
    for (std::int32_t i = 0; i < N_; ++i)
      if (std::isfinite(last_coll_[i])) last_coll_[i] = now_ - (now_ - last_coll_[i]) / f;
    predict_all_afresh();
  }

  void check_stall() {
    const double mft = sqrtT_ > 0.0 ? 1.0 / (rate1_ * sqrtT_) : kNever;
    if (now_ - stall_time_ < 1e-9 * mft) {
      std::string msg = "event engine: the run stalls (" + std::to_string(events_ - stall_events_) +
                        " events while the clock advanced " + core::format_number(now_ - stall_time_) +
                        ", less than 1e-9 mean free times): ";
      const std::uint64_t coll = ncoll_ - stall_coll_, tc = tc_elastic_ - stall_tc_;
      const double alpha_min = *std::min_element(alpha_.begin(), alpha_.end());
      if (tc_abs_ > 0.0 && coll > 0 && 2 * tc > coll)
        // the TC model made most of them elastic: not a collapse it can break, but pairs that
        // keep no relative speed after an inelastic collision (alpha_ij ~ 0) and so stick
        msg += "the TC model made " + std::to_string(tc) + " of its " + std::to_string(coll) +
               " collisions elastic, so pairs are sticking: the smallest restitution, " + core::format_number(alpha_min) +
               ", leaves them no relative speed; raise it (mixture.alpha / alpha_ij)";
      else
        msg += "inelastic collapse? Enable or raise engine.tc";
      throw core::RunError(msg);
    }
    stall_events_ = events_;
    stall_time_ = now_;
    stall_coll_ = ncoll_;
    stall_tc_ = tc_elastic_;
  }

  void advance_collisions(std::uint64_t n) { run_until(ncoll_ + n, std::numeric_limits<std::uint64_t>::max()); }
  /// The event loop: events until `collisions` collisions or `events` events, whichever first.
  void run_until(std::uint64_t collisions, std::uint64_t events) {
    while (ncoll_ < collisions && events_ < events) {
      step();
      if (ncoll_ >= next_resort_) resort();
    }
  }
  /// In chunks of check_events_ events, between which a SIGINT/SIGTERM stops the run
  /// (core/interrupt.hpp): the same events as one run_until(), the check outside the event loop.
  void advance_to_cpp(double cpp) {
    const double target = std::ceil(cpp * 0.5 * N_ - 1e-9);
    while (target > static_cast<double>(ncoll_)) {
      run_until(static_cast<std::uint64_t>(target), events_ + check_events_);
      if (target > static_cast<double>(ncoll_) && core::interrupted())
        core::throw_interrupted(2.0 * static_cast<double>(ncoll_) / N_, force_elastic_);
    }
  }

  /// Elastic equilibration, then all cooling clocks and counters start at zero.
  void equilibrate(double cpp) {
    if (cpp > 0.0) {
      force_elastic_ = true;
      advance_to_cpp(cpp);
      force_elastic_ = false;
    }
    ncoll_ = 0;
    if (!reference_) next_resort_ = resort_every_;
    events_ = 0;
    stall_events_ = 0;
    stall_time_ = now_;
    stall_coll_ = 0;
    stall_tc_ = 0;
    tc_elastic_ = 0;
    virial_ = 0.0;
    std::fill(pair_coll_.begin(), pair_coll_.end(), 0);
    tau_ = 0.0;
    t_tau_ = now_;
    t_unscaled_acc_ = 0.0;
    t_at_scale_ = now_;
    ln_scale_ = 0.0;
    KE_ = peculiar_kinetic_energy(nullptr);
    queue_.rebuild();  // relink after peculiar_kinetic_energy()'s use of the links
    KE_target_ = KE_check_ = KE_;
    update_temperature();
    set_rebase_time();
  }

  // ---- observation -------------------------------------------------------------------------
  double pos_x(std::int32_t i) const { return p_[i].x + p_[i].vx * (now_ - p_[i].t); }
  double pos_y(std::int32_t i) const { return p_[i].y + p_[i].vy * (now_ - p_[i].t); }
  double pos_z(std::int32_t i) const { return p_[i].z + p_[i].vz * (now_ - p_[i].t); }

  double min_gap_impl(bool relative) const {
    double g = std::numeric_limits<double>::infinity();
    // The gap of i (at xi, yi, zi) and j at image (kx, ky, kz). A pair is skipped without its
    // square root when its squared distance exceeds (sigma + gap)^2 by more than round-off, so
    // the smallest gap is the same double as over every pair.
    auto gap = [&](double xi, double yi, double zi, const double* sig_i, std::int32_t j, int kx, int ky, int kz) {
      const double rx = (xi - pos_x(j)) - kx * L_;
      const double ry = (yi - pos_y(j)) - ky * L_;
      const double rz = (zi - pos_z(j)) - kz * L_;
      const double sab = sig_i[p_[j].sp];
      const double d2 = rx * rx + ry * ry + rz * rz;
      if (std::isfinite(g)) {
        const double reach = relative ? sab * (1.0 + g) : sab + g;
        if (reach > 0 && d2 > reach * reach * (1.0 + 1e-12)) return;
      }
      const double d = std::sqrt(d2) - sab;
      g = std::min(g, relative ? d / sab : d);
    };
    for (std::int32_t i = 0; i < N_; ++i) {
      const double xi = pos_x(i), yi = pos_y(i), zi = pos_z(i);
      const double* sig_i = &sig_[static_cast<std::size_t>(p_[i].sp) * s_];
      if (reference_) {
        for (std::int32_t j = i + 1; j < N_; ++j)
          gap(xi, yi, zi, sig_i, j, static_cast<int>(std::nearbyint((xi - pos_x(j)) / L_)),
              static_cast<int>(std::nearbyint((yi - pos_y(j)) / L_)), static_cast<int>(std::nearbyint((zi - pos_z(j)) / L_)));
        continue;
      }
      // Each pair and image once: from i, the cells of the half of its stencil that follows its own
      // cell in (z, y, x) order, and in its own cell the j > i (a pair's range is within both
      // partners' ranges, so the one whose half holds the other sees it; the offsets d and -d of one
      // pair give the same gap to the bit: (a - b) - kL = -((b - a) + kL) in floating point). The
      // full stencil with j > i took a third of a `granmix run` at N = 32 000 sampling every cpp
      // (the default), 16 % after this (perf). (A version reading the neighbour-cell tables, and one
      // gathering the candidates first, ran no faster: the time is in the loads of the cell lists
      // and particles.)
      const int r = range_a_[p_[i].sp];
      auto visit = [&](std::int32_t j, int kx, int ky, int kz) { gap(xi, yi, zi, sig_i, j, kx, ky, kz); };
      const int z_lo[3] = {-r, -r, 1}, z_hi[3] = {r, r, r};
      const int y_lo[3] = {-r, 1, 0}, y_hi[3] = {r, r, 0};
      const int x_lo[3] = {1, 0, 0}, x_hi[3] = {r, 0, 0};
      const int o[3] = {0, 0, 0};
      for_cells(i, z_lo, z_hi, visit);
      for_cells(i, y_lo, y_hi, visit);
      for_cells(i, x_lo, x_hi, visit);
      for_cells(i, o, o, [&](std::int32_t j, int kx, int ky, int kz) {
        if (j > i) visit(j, kx, ky, kz);
      });
    }
    return g;
  }
  double min_gap_over_sigma() const { return min_gap_impl(true); }

  /// The time of the dynamics without rescaling (Observables::time, Snapshot::time).
  double unscaled_time() const { return t_unscaled_acc_ + std::exp(ln_scale_) * (now_ - t_at_scale_); }

  Observables observe() const {
    Observables o;
    o.time = unscaled_time();
    o.cpp = 2.0 * static_cast<double>(ncoll_) / N_;
    o.tau = tau_ + 0.5 * nuH_coef_ * sqrtT_ * (now_ - t_tau_);
    double P[3] = {0, 0, 0}, M = 0;
    for (std::int32_t i = 0; i < N_; ++i) {
      const double m = mass_[p_[i].sp];
      P[0] += m * p_[i].vx; P[1] += m * p_[i].vy; P[2] += m * p_[i].vz;
      M += m;
    }
    const double V[3] = {P[0] / M, P[1] / M, P[2] / M};
    std::vector<double> sum(static_cast<std::size_t>(s_), 0.0);
    for (std::int32_t i = 0; i < N_; ++i) {
      const double ux = p_[i].vx - V[0], uy = p_[i].vy - V[1], uz = p_[i].vz - V[2];
      sum[p_[i].sp] += mass_[p_[i].sp] * (ux * ux + uy * uy + uz * uz);
    }
    o.T_i.resize(static_cast<std::size_t>(s_));
    o.T = 0.0;
    for (int a = 0; a < s_; ++a) {
      o.T_i[a] = Ni_[a] > 0 ? sum[a] / (3.0 * static_cast<double>(Ni_[a])) : 0.0;
      o.T += static_cast<double>(Ni_[a]) / N_ * o.T_i[a];
    }
    o.lnT_unscaled = std::log(o.T) - 2.0 * ln_scale_;
    o.T_unscaled = std::exp(o.lnT_unscaled);
    o.collisions.assign(static_cast<std::size_t>(s_ * s_), 0);
    for (int a = 0; a < s_; ++a)
      for (int b = a; b < s_; ++b) o.collisions[a * s_ + b] = o.collisions[b * s_ + a] = pair_coll_[a * s_ + b];
    o.events = events_;
    o.tc_elastic = tc_elastic_;
    o.virial = virial_;
    o.min_gap = min_gap_impl(false);
    return o;
  }

  core::Snapshot snapshot() const {
    core::Snapshot sn;
    sn.L = L_;
    sn.time = unscaled_time();
    sn.cpp = 2.0 * static_cast<double>(ncoll_) / N_;
    sn.tau = tau_ + 0.5 * nuH_coef_ * sqrtT_ * (now_ - t_tau_);
    sn.x.resize(N_); sn.y.resize(N_); sn.z.resize(N_);
    sn.vx.resize(N_); sn.vy.resize(N_); sn.vz.resize(N_);
    sn.species.resize(N_);
    auto wrap = [&](double v) {
      double w = v - L_ * std::floor(v / L_);
      return w >= L_ ? 0.0 : w;
    };
    for (std::int32_t i = 0; i < N_; ++i) {
      const std::int32_t k = id_[i];
      sn.x[k] = wrap(pos_x(i));
      sn.y[k] = wrap(pos_y(i));
      sn.z[k] = wrap(pos_z(i));
      sn.species[k] = p_[i].sp;
      sn.vx[k] = p_[i].vx; sn.vy[k] = p_[i].vy; sn.vz[k] = p_[i].vz;
    }
    sn.mass = mass_;
    sn.diameter.resize(static_cast<std::size_t>(s_));
    for (int a = 0; a < s_; ++a) sn.diameter[a] = sig_[a * s_ + a];
    return sn;
  }

  std::size_t memory_bytes() const {
    auto b = [](const auto& v) { return v.capacity() * sizeof(typename std::decay_t<decltype(v)>::value_type); };
    return b(p_) + b(lc_) + b(id_) + b(next_) +
           b(head_) + b(pred_) + b(last_coll_) +
           queue_.memory_bytes();
  }

  // configuration
  int s_ = 1;
  std::int32_t N_ = 0;
  double L_ = 0;
  std::vector<double> mass_, sig_, alpha_;
  std::vector<double> far2_;  // (kFarRange sigma_ab)^2 per species pair
  std::vector<std::int64_t> Ni_;
  bool reference_ = false, rescale_ = true, force_elastic_ = false;
  bool avx512_ = false;  // best_of_candidates() eight pairs at a time (engine.simd)
  double tc_ = 0, tc_abs_ = 0, rate1_ = 0, nuH_coef_ = 0, virial_coef_ = 0;
  // cells
  int M_ = 0;
  double w_ = 0;
  std::vector<int> range_ab_, range_a_;
  std::vector<std::vector<int>> layers_;
  std::vector<Stencil> cube_;                // cube_[r]: neighbour-cell table of [-r, r]^3
  std::vector<std::array<Stencil, 6>> face_;  // face_[r][2 d + (dir > 0)]: of the face layer
  BigVector<std::int32_t> head_;
  bool two_entries_ = false;  // gather_cells() reads two list entries per cell in passes, else three
  bool prefetch_next_ = true;  // step() prefetches for the next events (see kPrefetchNextMinN)
  BigVector<std::int32_t> next_;  // link of particle j at next_[j + 1]; next_[0] = -1 (see gather())
  BigVector<std::int16_t> lc_;
  BigVector<std::int32_t> id_;  // caller's id of each (spatially sorted) particle
  std::uint64_t resort_every_ = 0, next_resort_ = std::numeric_limits<std::uint64_t>::max();
  // particles
  BigVector<Particle> p_;  // one 64-byte cache line per particle
  BigVector<Prediction> pred_;  // each particle's predicted collision: 16 bytes, one load
  BigVector<double> last_coll_;
  CalendarQueue queue_;  // one event key per particle: its collision or cell crossing
  std::vector<std::int32_t> cand_j_;  // candidate buffer of gather() / best_of_candidates()
  std::vector<std::uint8_t> cand_w_;
  std::vector<int> scratch_off_;             // gather()'s cell table for ranges above kTableRange
  std::vector<std::uint8_t> scratch_code_;
  std::size_t ncand_ = 0;
  // clocks and energy
  double now_ = 0, KE_ = 0, KE_target_ = 0, sqrtT_ = 0;  // KE_: peculiar (centre-of-mass frame)
  double KE_check_ = 0;  ///< KE_ at which a rescale or (without rescaling) a fresh sum is next due, x 16
  double ln_scale_ = 0, t_unscaled_acc_ = 0, t_at_scale_ = 0, tau_ = 0, t_tau_ = 0;
  double clock_base_ = 0, rebase_at_ = 0, rebase_length_ = 0, m_min_ = 1;  // rebase_clock()
  std::vector<double> far_time_;  // per species pair: set_collision()'s filter (set_rebase_time())
  // counters
  std::uint64_t ncoll_ = 0, events_ = 0, tc_elastic_ = 0;
  std::vector<std::uint64_t> pair_coll_;
  double virial_ = 0;
  std::uint64_t stall_window_ = 0, stall_events_ = 0, stall_coll_ = 0, stall_tc_ = 0;
  std::uint64_t check_events_ = kInterruptCheckEvents;  ///< events between interrupt checks (advance_to_cpp())
  double stall_time_ = 0;
  bool log_on_ = false;
  std::vector<CollisionRecord> log_;
};

std::string resolve_event_simd(const std::string& requested) {
#if defined(GRANMIX_EVENT_AVX512)
  const bool has = core::cpu_has_avx512();
#else
  const bool has = false;
#endif
  if (requested == "auto") return has ? "avx512" : "sse2";
  if (requested == "sse2") return requested;
  if (requested == "avx512") {
    if (!has)
      throw core::InputError("engine.simd = \"avx512\": this CPU (or this build) has no AVX-512 F and DQ; allowed here: \"auto\", \"sse2\"");
    return requested;
  }
  throw core::InputError("engine.simd = \"" + requested + "\" is not allowed; allowed values: \"auto\", \"avx512\", \"sse2\"");
}

EventEngine::EventEngine(const core::Mixture& mixture, const core::EngineSettings& engine,
                         const core::RunSettings& run, const core::Snapshot& initial)
    : impl_(std::make_unique<Impl>(mixture, engine, run, initial)) {
  impl_->equilibrate(0.0);
}

EventEngine::EventEngine(const core::Scene& scene, const core::BoxCount& box, std::uint64_t seed)
    : impl_(std::make_unique<Impl>(scene.mixture, scene.engine, scene.run,
                                   core::make_initial_state(scene.mixture, box, seed))) {
  if (!(scene.run.equilibrate_cpp >= 0.0))
    throw core::InputError("run.equilibrate_cpp = " + core::format_number(scene.run.equilibrate_cpp) + " must be >= 0");
  impl_->equilibrate(scene.run.equilibrate_cpp);
}

EventEngine::~EventEngine() = default;

void EventEngine::advance_to_cpp(double cpp) { impl_->advance_to_cpp(cpp); }
Observables EventEngine::observe() const { return impl_->observe(); }
core::Snapshot EventEngine::snapshot() const { return impl_->snapshot(); }
double EventEngine::cpp() const { return 2.0 * static_cast<double>(impl_->ncoll_) / impl_->N_; }
void EventEngine::advance_collisions(std::uint64_t n) { impl_->advance_collisions(n); }
void EventEngine::record_collisions(bool on) { impl_->log_on_ = on; }
const std::vector<CollisionRecord>& EventEngine::collision_log() const { return impl_->log_; }
double EventEngine::min_gap() const { return impl_->min_gap_impl(false); }
double EventEngine::min_gap_over_sigma() const { return impl_->min_gap_impl(true); }
double EventEngine::kinetic_energy() const { return impl_->exact_kinetic_energy(); }
void EventEngine::momentum(double p[3]) const {
  p[0] = p[1] = p[2] = 0.0;
  for (std::int32_t i = 0; i < impl_->N_; ++i) {
    const double m = impl_->mass_[impl_->p_[i].sp];
    p[0] += m * impl_->p_[i].vx;
    p[1] += m * impl_->p_[i].vy;
    p[2] += m * impl_->p_[i].vz;
  }
}
std::uint64_t EventEngine::collisions() const { return impl_->ncoll_; }
std::uint64_t EventEngine::events() const { return impl_->events_; }
double EventEngine::time() const { return impl_->clock_base_ + impl_->now_; }
int EventEngine::cells_per_side() const { return impl_->reference_ ? 0 : impl_->M_; }
int EventEngine::gather_entries() const { return impl_->reference_ ? 0 : (impl_->two_entries_ ? 2 : 3); }
std::size_t EventEngine::memory_bytes() const { return impl_->memory_bytes(); }

}  // namespace granmix::engine
