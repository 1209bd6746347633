#pragma once
/// \file soft_impl.hpp
/// The soft-sphere engine as a class template on the Kokkos execution space (instantiated for
/// the default space by make_soft_engine, and for each enabled backend by the tests). Host
/// orchestration only: every loop over particles is a kernel of kernels/. No KOKKOS_LAMBDA in
/// this class: nvcc refuses an extended lambda in a private member function, and one in a member
/// function may capture `this` (a host pointer on the device); kernels are free functions.
///
/// Step: drift (every particle: v <- s v with the last step's rescaling factor s when the run
/// rescales, and x <- x + v dt) and touched_kick (only the particles that had a force at the last
/// step: the rest of the previous step's second half-kick and this step's first one, with their
/// changes of the kept kinetic sums) -> neighbour list rebuilt when a particle moved more than
/// skin/2 (the particles are then permuted into cell order, so that neighbours are close in
/// memory, the half list is ordered by the pairs' gaps, and the kept velocity sums are recomputed
/// exactly) -> contact_forces_step (the pairs that may be near contact, which append every
/// particle they push to the touched list; then the accelerations of the last and the new touched
/// particles and the kinetic-sum changes of the completion) -> a one-thread "finalize" kernel that
/// folds the step's sums, accumulates contacts, clocks and the next rescaling factor on the
/// device. Only drift streams every particle (x and v), with no reduction. The host reads one
/// small copy per step (the kept |v|^2 bound, the touched particles' largest |v|^2, the factor s)
/// and, on host backends, the touched count; the state View at checks and samples.
///
/// Owner blocks (host backends, kernels/neighbor.hpp: kPairRows, TouchedLists): thread t owns
/// a block of the particles in every pass (drift and kick fused, the pair pass over the pairs whose
/// first particle is its, its touched list, its accelerations), so its particles' cache lines stay
/// in its core; each rebuild moves the blocks toward the threads' measured speeds (balance()). On
/// devices, or with kernels::StepPath::kFlat, the passes above run as separate kernels over all
/// particles and list entries.
///
/// Storage order: the per-particle Views are in the bin order of the last rebuild; id_ maps a
/// slot to the particle's original index, and snapshot() and error messages use the original
/// order. Between steps the velocity Views hold v + a dt/2 short of the full-step velocity
/// (v_offset_ = dt/2), except right after setup (v_offset_ = 0).
#include <Kokkos_Core.hpp>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

#include "granmix/analysis/spectra.hpp"
#include "granmix/core/error.hpp"
#include "granmix/core/format.hpp"
#include "granmix/core/initial_state.hpp"
#include "granmix/core/interrupt.hpp"
#include "granmix/engine/engine.hpp"
#include "granmix/engine/soft.hpp"
#include "granmix/physics/spring_dashpot.hpp"
#include "kernels/contact.hpp"
#include "kernels/integrate.hpp"
#include "kernels/modes.hpp"
#include "kernels/neighbor.hpp"
#include "kernels/step_state.hpp"

namespace granmix::engine {

/// State View layout (device doubles): kernels/step_state.hpp.
using SoftState = kernels::SoftState;

class SoftEngineBase : public Engine {
 public:
  virtual SoftStats stats() const = 0;
  /// The mode record of the current state from on-device sums (see SoftEngine::mode_record).
  virtual analysis::ModeRecord mode_record(const analysis::ModeRecorder& recorder) const = 0;
};

/// Whether make_soft_engine runs the engine on Kokkos::Serial: when the default execution space
/// is a host space with one thread, or the box is small for its threads (`particles`; -1: not
/// known). A one-thread OpenMP parallel region still costs libgomp's team
/// start and a futex wake per kernel (strace: ~4 futex calls per step), and Serial adds with plain
/// instructions instead of atomics. Serial against one OpenMP thread, pinned, alternately
/// (bench_soft --space serial/default): N = 782 1.8-1.9x, 16 000 1.16-1.18x, 32 768 1.11-1.15x,
/// 262 144 1.10-1.13x. Also for fewer than kSerialParticlesPerThread particles per host thread:
/// a step of a small box is a few microseconds, and each of its three fork/joins costs ~3 us.
/// 2 threads against one Serial thread (bench_soft, 2-3 alternating rounds, 2026-12-17): N = 782
/// 0.43x, 1300 0.60x, 2048 0.89x, 4096 1.30x, 32 768 1.56-1.74x; so below 1536 per thread
/// (3072 for 2 threads) one thread is faster.
constexpr long kSerialParticlesPerThread = 1536;
inline bool soft_engine_runs_serial(long particles = -1) {
#if defined(KOKKOS_ENABLE_SERIAL)
  using DefaultMem = Kokkos::DefaultExecutionSpace::memory_space;
  const long threads = Kokkos::DefaultExecutionSpace().concurrency();
  return Kokkos::SpaceAccessibility<Kokkos::HostSpace, DefaultMem>::accessible &&
         (threads == 1 || (particles >= 0 && particles < kSerialParticlesPerThread * threads));
#else
  (void)particles;
  return false;
#endif
}

template <class ExecSpace>
class SoftEngine final : public SoftEngineBase {
 public:
  using Mem = typename ExecSpace::memory_space;
  /// The space of the one-thread kernels (finalize, the count reset): Serial on a threaded host
  /// backend, where a fork/join of all threads costs more than such a kernel; else ExecSpace.
#if defined(KOKKOS_ENABLE_SERIAL)
  using Small = std::conditional_t<Kokkos::SpaceAccessibility<Kokkos::HostSpace, Mem>::accessible, Kokkos::Serial,
                                   ExecSpace>;
#else
  using Small = ExecSpace;
#endif
  using Vec = Kokkos::View<double*, Mem>;

  /// `path`: kernels::StepPath (kFlat: the device passes on any backend, for tests).
  SoftEngine(const core::Scene& scene, const core::BoxCount& box, std::uint64_t seed, ExecSpace exec = ExecSpace(),
             kernels::StepPath path = kernels::StepPath::kAuto)
      : exec_(exec), scene_(scene), box_(box), path_(path) {
    core::Snapshot init = core::make_initial_state(scene.mixture, box, seed);
    setup(init, /*release=*/true);
  }
  /// Start from a given state (used by tests and to share a configuration with the event engine).
  SoftEngine(const core::Scene& scene, const core::BoxCount& box, const core::Snapshot& init, ExecSpace exec = ExecSpace(),
             kernels::StepPath path = kernels::StepPath::kAuto)
      : exec_(exec), scene_(scene), box_(box), path_(path) {
    core::Snapshot& in = const_cast<core::Snapshot&>(init);  // only read: release = false
    setup(in, /*release=*/false);
  }

  std::string kind() const override { return "soft"; }

  void advance_to_cpp(double target) override {
    if (!equilibrated_) equilibrate();
    advance_counting(target, /*cooling=*/true);
  }

  /// Steps without any contact after which a run stops (default 10^7; tests).
  void set_stall_steps(std::uint64_t n) { stall_steps_ = n; }

  /// Advance a fixed number of steps (tests, benchmarks).
  void step_n(std::uint64_t n) {
    for (std::uint64_t s = 0; s < n; ++s) step();
    check();
  }

  Observables observe() const override {
    const auto st = host_state();
    const auto ks = host_kick();
    Observables o;
    const int S = S_;
    o.time = st[SoftState::kTimeUnscaled];
    o.tau = st[SoftState::kTau];
    double contacts = 0;
    o.collisions.assign(static_cast<std::size_t>(S * S), 0);
    for (int a = 0; a < S; ++a)
      for (int b = a; b < S; ++b) {
        const double c = st[SoftState::kContacts + a * S + b] - contacts_at_start_[a * S + b];
        contacts += c;
        o.collisions[a * S + b] = o.collisions[b * S + a] = static_cast<std::uint64_t>(c + 0.5);
      }
    o.cpp = 2.0 * contacts / static_cast<double>(N_);
    double ke = 0;
    o.T_i.resize(S);
    for (int s = 0; s < S; ++s) {
      ke += ks[s];
      o.T_i[s] = counts_[s] > 0 ? ks[s] / (3.0 * counts_[s]) : 0.0;
    }
    o.T = ke / (3.0 * N_);
    o.lnT_unscaled = std::log(o.T) + st[SoftState::kLnRatio];
    o.T_unscaled = std::exp(o.lnT_unscaled);
    o.events = steps_ - steps_at_start_;  // since cooling started, as the event engine counts
    o.virial = st[SoftState::kVirial];
    o.min_gap = min_gap();
    return o;
  }

  core::Snapshot snapshot() const override {
    core::Snapshot s;
    s.L = L_;
    const auto st = host_state();
    s.time = st[SoftState::kTimeUnscaled];  // as Observables::time (the clock of the unscaled dynamics)
    s.tau = st[SoftState::kTau];
    s.cpp = observe().cpp;
    // Back to the original particle order; velocities completed to full step (v + a v_offset_).
    auto hid = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), id_);
    // out[id] = v (+ a v_offset_ for velocities), in the original particle order
    auto copy = [&](const Vec& v, const Vec* a, std::vector<double>& out) {
      auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), v);
      out.resize(h.extent(0));
      for (std::size_t k = 0; k < h.extent(0); ++k) out[hid(k)] = h(k);
      if (!a) return;
      auto ha = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), *a);
      for (std::size_t k = 0; k < h.extent(0); ++k) out[hid(k)] += ha(k) * v_offset_;
    };
    copy(x_, nullptr, s.x);
    copy(y_, nullptr, s.y);
    copy(z_, nullptr, s.z);
    copy(vx_, &ax_, s.vx);
    copy(vy_, &ay_, s.vy);
    copy(vz_, &az_, s.vz);
    auto hs = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), species_);
    s.species.resize(hs.extent(0));
    for (std::size_t k = 0; k < hs.extent(0); ++k) s.species[hid(k)] = hs(k);
    s.mass = scene_.mixture.mass;
    s.diameter = scene_.mixture.diameter;
    return s;
  }

  SoftStats stats() const override {
    SoftStats st;
    st.steps = steps_ - steps_at_start_;  // of the cooling run (the equilibration's not counted)
    st.dt = dt_;
    st.k = k_;
    st.max_overlap_over_sigma = max_overlap_seen_;
    st.wall_seconds_stepping = wall_;
    st.particle_steps_per_second = wall_ > 0 ? static_cast<double>(steps_) * static_cast<double>(N_) / wall_ : 0.0;
    st.threads = static_cast<int>(exec_.concurrency());
    st.backend = ExecSpace::name();
    st.list_builds = builds_;
    st.list_pairs = static_cast<std::uint64_t>(list_.total);
    return st;
  }

  /// The record of the lowest-shell modes of the current state, summed on the device
  /// (kernels/modes.hpp) with the full-step velocities snapshot() reports (v + a v_offset_), so it
  /// equals recorder.record(snapshot()) up to round-off, without a snapshot: the host reads
  /// 8 doubles per wave vector, 5 per species and the clocks. The recorder's vectors are copied to
  /// the device on the first call (and again only when another recorder's vectors differ).
  /// Throws core::InputError when the recorder's L or N differs from the engine's.
  analysis::ModeRecord mode_record(const analysis::ModeRecorder& recorder) const override {
    if (recorder.L() != L_ || recorder.N() != static_cast<std::int64_t>(N_))
      throw core::InputError("soft engine: the mode recorder (L = " + core::format_number(recorder.L()) + ", N = " +
                             std::to_string(recorder.N()) + ") differs from the engine's (L = " + core::format_number(L_) +
                             ", N = " + std::to_string(N_) + ")");
    const auto& vecs = recorder.vectors();
    const int nv = static_cast<int>(vecs.size());
    if (!(vecs == mode_vectors_host_) || mode_sums_.extent(0) == 0) {
      std::vector<int> flat(3 * vecs.size());
      for (std::size_t v = 0; v < vecs.size(); ++v) {
        flat[3 * v] = vecs[v].nx;
        flat[3 * v + 1] = vecs[v].ny;
        flat[3 * v + 2] = vecs[v].nz;
      }
      mode_vectors_ = kernels::make_mode_vectors<Mem>(flat.data(), nv);
      mode_vectors_host_ = vecs;
      mode_sums_ = Vec("granmix::soft::mode_sums", kernels::mode_sum_count(nv, S_));
    }
    kernels::mode_sums(exec_, x_, y_, z_, vx_, vy_, vz_, ax_, ay_, az_, v_offset_, species_, mass_, L_, mode_vectors_,
                       mode_sums_);
    exec_.fence();  // the host reads the sums next
    auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), mode_sums_);
    std::vector<analysis::FourierMode> modes(vecs.size());
    for (int v = 0; v < nv; ++v) {
      auto& md = modes[static_cast<std::size_t>(v)];
      md.n = vecs[static_cast<std::size_t>(v)];
      md.p = {analysis::Complex(h(8 * v), h(8 * v + 1)), analysis::Complex(h(8 * v + 2), h(8 * v + 3)),
              analysis::Complex(h(8 * v + 4), h(8 * v + 5))};
      md.density = analysis::Complex(h(8 * v + 6), h(8 * v + 7));
    }
    const unsigned t0 = kernels::mode_thermal_offset(nv);
    std::vector<std::int64_t> Ni(static_cast<std::size_t>(S_));
    std::vector<double> mv2(static_cast<std::size_t>(S_));
    std::vector<std::array<double, 3>> mv(static_cast<std::size_t>(S_));
    for (int sp = 0; sp < S_; ++sp) {
      const unsigned b = t0 + 5u * static_cast<unsigned>(sp);
      Ni[static_cast<std::size_t>(sp)] = static_cast<std::int64_t>(h(b) + 0.5);
      mv2[static_cast<std::size_t>(sp)] = h(b + 1);
      mv[static_cast<std::size_t>(sp)] = {h(b + 2), h(b + 3), h(b + 4)};
    }
    const auto th = analysis::thermal_state_from_sums(scene_.mixture.mass, Ni, mv2, mv);
    const auto st = host_state();
    return recorder.record(modes, th.T, th.norm, st[SoftState::kTimeUnscaled], cpp_now(), st[SoftState::kTau]);
  }

  double dt() const { return dt_; }
  /// Elastic energy sum_pairs k delta^2/2 stored in the contacts at the last force evaluation.
  double elastic_energy() const { return host_state()[SoftState::kEnergyElastic]; }
  double stiffness() const { return k_; }
  const kernels::PairList<Mem>& pair_list() const { return list_; }
  /// Owner blocks of the step passes (kernels/neighbor.hpp, kPairRows): the host backend's
  /// threads, 1 on devices or with kernels::StepPath::kFlat.
  int owner_blocks() const { return touched_.blocks; }
  /// The owner blocks' sizes in chunks of kernels::kPairRows particles, cumulative
  /// (owner_blocks() + 1 values, the last the chunk count; each block takes that share of every
  /// size class); they follow the threads' measured speeds from build to build.
  const std::vector<int>& owner_block_chunks() const { return block_totals_; }
  /// Owner blocks to take at the next list build instead of the measured balance (tests; a user
  /// who knows the cost of the blocks). Throws core::InputError unless `chunks` has
  /// owner_blocks() + 1 non-decreasing values from 0 to the chunk count.
  void set_owner_block_chunks(const std::vector<int>& chunks) {
    const int P = touched_.blocks, C = (N_ + kernels::kPairRows - 1) / kernels::kPairRows;
    bool ok = touched_.owned && static_cast<int>(chunks.size()) == P + 1 && chunks.front() == 0 && chunks.back() == C;
    for (int t = 0; ok && t < P; ++t) ok = chunks[t] <= chunks[t + 1];
    if (!ok)
      throw core::InputError("soft engine: owner block chunks must be " + std::to_string(P + 1) +
                             " non-decreasing values from 0 to " + std::to_string(C) + " (owner blocks on a host backend)");
    pending_chunks_ = chunks;
  }

 private:
  /// `release`: free each host array of `init` once it is on the device (the engine owns it).
  void setup(core::Snapshot& init, bool release) {
    const auto& m = scene_.mixture;
    const auto& e = scene_.engine;
    S_ = m.species();
    N_ = static_cast<int>(init.size());
    L_ = init.L;
    counts_.assign(S_, 0.0);
    for (int sp : init.species) counts_[sp] += 1.0;
    rescale_ = scene_.run.rescale;
    // Hardness and time step (physics/spring_dashpot.hpp): one k for all pairs from the target
    // overlap at the initial mixture temperature; dt = shortest contact time / steps_per_contact.
    double ke = 0;
    for (int i = 0; i < N_; ++i)
      ke += init.mass[init.species[i]] *
            (init.vx[i] * init.vx[i] + init.vy[i] * init.vy[i] + init.vz[i] * init.vz[i]);
    T0_ = ke / (3.0 * N_);
    if (!(T0_ > 0) || !std::isfinite(T0_)) throw core::InputError("soft engine: the initial temperature must be positive and finite");
    target_overlap_ = e.overlap;
    // One stiffness for all pairs gives every pair the same overlap length at its rms speed,
    // engine.overlap x sigma12, so a pair smaller than sigma12 overlaps by more of its own contact
    // distance: engine.overlap x sigma12 / sigma_ab. Above 0.1 (engine.overlap's own bound, at
    // sigma12) small spheres pass into each other: at size ratio 20 and engine.overlap = 0.1 the
    // 2-2 overlap was 1.05 sigma22, 100+ small pairs sat closer than sigma22 / 2, and the run
    // ended with status 0, T1/T2 0.134 against the event engine's 0.696 (a helper's probe), its
    // overlap check (in sigma12) blind to it.
    for (int a = 0; a < S_; ++a)
      for (int b = a; b < S_; ++b) {
        const double rel = e.overlap * m.sigma_ref() / m.sigma_ij(a, b);
        if (rel > kMaxPairOverlap * (1.0 + 1e-12)) {
          // the largest engine.overlap allowed, rounded down to six digits (rounded to nearest,
          // 0.1 / 10.5 read 0.00952381, which is itself refused: a helper's probe)
          const double most = kMaxPairOverlap * m.sigma_ij(a, b) / m.sigma_ref();
          const double unit = std::pow(10.0, std::floor(std::log10(most)) - 5.0);
          const std::string most_text = core::format_number(std::floor(most / unit * (1.0 + 1e-12)) * unit);
          throw core::InputError(
              "engine.overlap = " + core::format_number(e.overlap) + " gives the " + std::to_string(a + 1) + "-" + std::to_string(b + 1) +
              " pair (sigma = " + core::format_number(m.sigma_ij(a, b) / m.sigma_ref()) + " sigma12) an overlap of " + core::format_number(rel, 12) +
              " of its contact distance at its rms speed, above the " + core::format_number(kMaxPairOverlap) +
              " allowed: use engine.overlap <= " + most_text);
        }
      }
    k_ = physics::stiffness_for_overlap(T0_, e.overlap, m.sigma_ref());
    // The skin in units of sigma12, the length the time step scales with (k from the overlap at
    // sigma12): a particle's travel per step is then the same fraction of the skin at any size
    // ratio, and so is the number of steps between list builds. In units of the smallest
    // diameter (as before 2026-12-21), size ratio 3 rebuilt twice as often as size ratio 1;
    // 0.3 sigma12 runs 1.19x as fast there as 0.3 sigma_min did (bench_soft --versus-skin, README).
    skin_ = e.skin * m.sigma_ref();
    double tc_min = 1e300;
    pairs_.sigma = Kokkos::View<double**, Mem>("granmix::soft::pair_sigma", S_, S_);
    pairs_.k = Kokkos::View<double**, Mem>("granmix::soft::pair_k", S_, S_);
    pairs_.gamma = Kokkos::View<double**, Mem>("granmix::soft::pair_gamma", S_, S_);
    pairs_.cutoff = Kokkos::View<double**, Mem>("granmix::soft::pair_cutoff", S_, S_);
    pairs_.inv_sigma_ref = 1.0 / m.sigma_ref();
    auto hs = Kokkos::create_mirror_view(pairs_.sigma), hk = Kokkos::create_mirror_view(pairs_.k),
         hg = Kokkos::create_mirror_view(pairs_.gamma), hc = Kokkos::create_mirror_view(pairs_.cutoff);
    gamma_cooling_.assign(S_ * S_, 0.0);
    cut_min_ = 1e300;
    double cut_max = 0;
    for (int a = 0; a < S_; ++a)
      for (int b = 0; b < S_; ++b) {
        const double mij = m.reduced_mass(a, b), beta = physics::damping_ratio(m.alpha_ij(a, b));
        hs(a, b) = m.sigma_ij(a, b);
        hk(a, b) = k_;
        gamma_cooling_[a * S_ + b] = 2.0 * beta * std::sqrt(k_ * mij);
        hg(a, b) = gamma_cooling_[a * S_ + b];
        hc(a, b) = m.sigma_ij(a, b) + skin_;
        cut_min_ = std::min(cut_min_, hc(a, b));
        cut_max = std::max(cut_max, hc(a, b));
        tc_min = std::min(tc_min, physics::contact_time(k_, mij, beta));
      }
    dt_ = tc_min / e.steps_per_contact;
    if (e.steps_per_contact < 10)
      throw core::InputError("engine.steps_per_contact = " + std::to_string(e.steps_per_contact) +
                             " gives a time step larger than the limit t_c/10 of the shortest contact (t_c = " +
                             core::format_number(tc_min) + ")");
    if (cut_max >= 0.5 * L_)
      throw core::InputError("soft engine: the box side L = " + core::format_number(L_) + " must exceed twice the largest cutoff " +
                             core::format_number(cut_max) + " (sigma_ij + skin); enlarge the box or reduce engine.skin");
    // Settings no run can get through, refused here rather than found after 1e7 steps (tens of
    // seconds; engine.overlap = 1e-300 stepped with dt = 0 for 20 s before its stop) or at the
    // first step (engine.skin = 1e-9: "a particle may have moved ... > skin" at step 1).
    if (!(dt_ > 0.0) || !std::isfinite(dt_))
      throw core::InputError("engine.overlap = " + core::format_number(e.overlap) + " gives a time step dt = " + core::format_number(dt_) +
                             " (the contact time underflows: contacts too stiff to integrate); raise engine.overlap");
    {
      const double per_step = dilute_contacts_per_step(T0_);
      const double limit = 20.0 * static_cast<double>(stall_steps_);
      if (!(per_step * limit >= 1.0))
        throw core::InputError("soft engine: a collision would take about " + core::format_number(1.0 / per_step) +
                               " steps (dilute-gas estimate at dt = " + core::format_number(dt_) + ", engine.overlap = " + core::format_number(e.overlap) +
                               ", mixture.phi = " + core::format_number(m.phi) + ", N = " + std::to_string(N_) + "), more than " +
                               core::format_number(limit) + ": raise engine.overlap (steps per collision scale as 1/overlap), lower " +
                               "engine.steps_per_contact, raise mixture.phi or box.N");
      double v2 = 0;
      for (std::size_t i = 0; i < init.vx.size(); ++i)
        v2 = std::max(v2, init.vx[i] * init.vx[i] + init.vy[i] * init.vy[i] + init.vz[i] * init.vz[i]);
      const double travel = std::sqrt(v2) * dt_;
      if (!(travel <= 0.5 * skin_))
        throw core::InputError("engine.skin = " + core::format_number(e.skin) + " (x sigma12 = " + core::format_number(skin_) +
                               ") is less than two steps' travel of the fastest particle (" + core::format_number(travel) +
                               " per step at dt = " + core::format_number(dt_) + "): the neighbour list would be rebuilt every step or " +
                               "outrun; raise engine.skin (default 0.3)");
    }
    {  // size classes: one cell grid for species of equal cutoffs (kernels/neighbor.hpp)
      std::vector<double> cut(static_cast<std::size_t>(S_ * S_));
      for (int a = 0; a < S_; ++a)
        for (int b = 0; b < S_; ++b) cut[a * S_ + b] = hc(a, b);
      class_of_ = kernels::size_classes(cut.data(), S_);
      kernels::set_size_classes(bins_, class_of_);
    }
    Kokkos::deep_copy(pairs_.sigma, hs);
    Kokkos::deep_copy(pairs_.k, hk);
    Kokkos::deep_copy(pairs_.gamma, hg);
    Kokkos::deep_copy(pairs_.cutoff, hc);

    auto alloc = [&](const char* label) { return Vec(std::string(label), N_); };
    // The initial state goes to the device one array at a time, each host array freed as soon
    // as it is copied (when the engine owns it), so the peak memory holds at most one of them
    // next to the device Views.
    auto put = [&](const Vec& v, std::vector<double>& src) {
      auto h = Kokkos::create_mirror_view(v);
      for (std::size_t i = 0; i < src.size(); ++i) h(i) = src[i];
      Kokkos::deep_copy(v, h);
      if (release) std::vector<double>().swap(src);
    };
    x_ = alloc("granmix::soft::x");
    put(x_, init.x);
    y_ = alloc("granmix::soft::y");
    put(y_, init.y);
    z_ = alloc("granmix::soft::z");
    put(z_, init.z);
    vx_ = alloc("granmix::soft::vx");
    put(vx_, init.vx);
    vy_ = alloc("granmix::soft::vy");
    put(vy_, init.vy);
    vz_ = alloc("granmix::soft::vz");
    put(vz_, init.vz);
    species_ = Kokkos::View<int*, Mem>("granmix::soft::species", N_);
    id_ = Kokkos::View<int*, Mem>("granmix::soft::id", N_);
    {
      auto h = Kokkos::create_mirror_view(species_);
      auto hi = Kokkos::create_mirror_view(id_);
      for (int i = 0; i < N_; ++i) {
        h(i) = init.species[i];
        hi(i) = i;
      }
      Kokkos::deep_copy(species_, h);
      Kokkos::deep_copy(id_, hi);
      if (release) std::vector<int>().swap(init.species);
    }
    ax_ = alloc("granmix::soft::ax");
    ay_ = alloc("granmix::soft::ay");
    az_ = alloc("granmix::soft::az");
    bx_ = alloc("granmix::soft::fx");
    by_ = alloc("granmix::soft::fy");
    bz_ = alloc("granmix::soft::fz");
    mass_ = Vec("granmix::soft::mass", S_);
    {
      auto h = Kokkos::create_mirror_view(mass_);
      for (int s = 0; s < S_; ++s) h(s) = m.mass[s];
      Kokkos::deep_copy(mass_, h);
    }
    state_ = Vec("granmix::soft::state", SoftState::kContacts + S_ * S_);
    sums_ = Vec("granmix::soft::contact_sums", kernels::contact_sum_count(S_));
    step_sums_ = Vec("granmix::soft::step_sums", kernels::step_scale_slot(S_) + 1);
    step_sums_host_ = Kokkos::create_mirror_view(step_sums_);
    touched_.flag = Kokkos::View<int*, Mem>("granmix::soft::touched_flag", N_);
    touched_.last = Kokkos::View<int*, Mem>("granmix::soft::touched_last", N_);
    touched_.next = Kokkos::View<int*, Mem>("granmix::soft::touched_next", N_);
    // Owner blocks (kernels/neighbor.hpp) on host backends: one per thread, each one slab of every
    // size class. The bin order is class by class: class g's particles start at the count of the
    // classes before it (rounded to whole chunks for the segments).
    constexpr bool host = Kokkos::SpaceAccessibility<Kokkos::HostSpace, Mem>::accessible;
    touched_.owned = host && path_ == kernels::StepPath::kAuto;
    touched_.blocks = touched_.owned ? std::max(1, static_cast<int>(exec_.concurrency())) : 1;
    const int P = touched_.blocks, C = (N_ + kernels::kPairRows - 1) / kernels::kPairRows;
    int G = 1;
    if (touched_.owned)
      for (int c : class_of_) G = std::max(G, c + 1);
    touched_.groups = G;
    class_chunks_.assign(G + 1, C);
    double start = 0;  // particles of the classes before g
    for (int g = 0; g < G; ++g) {
      class_chunks_[g] = static_cast<int>(std::lround(start / kernels::kPairRows));
      for (int a = 0; a < S_; ++a)
        if (class_of_[a] == g) start += counts_[a];
    }
    touched_.last_count = Kokkos::View<int*, Mem>("granmix::soft::touched_last_count", P * kernels::kCountStride);
    touched_.next_count = Kokkos::View<int*, Mem>("granmix::soft::touched_next_count", P * kernels::kCountStride);
    touched_.seg = Kokkos::View<int*, Mem>("granmix::soft::owner_segments", G * P + 1);
    touched_.region = Kokkos::View<int*, Mem>("granmix::soft::owner_regions", P + 1);
    list_.blocks = touched_.owned ? P : 0;
    block_totals_.assign(P + 1, 0);
    for (int t = 0; t <= P; ++t) block_totals_[t] = kernels::block_chunk(t, N_, P);
    set_blocks();
    if (touched_.owned && P > 1) {
      touched_.shared = Kokkos::View<int*, Mem>("granmix::soft::touched_shared", N_);
      touched_.seconds = Kokkos::View<double*, Mem>("granmix::soft::block_seconds", P * kernels::kSecondsStride);
    }
    max_overlap_ = Kokkos::View<double, Mem>("granmix::soft::max_overlap");
    {
      auto h = Kokkos::create_mirror_view(state_);
      h(SoftState::kScale) = 1.0;
      h(SoftState::kT) = T0_;
      Kokkos::deep_copy(state_, h);
    }
    // Enskog-style reference frequency for tau: nu_H = (16 sqrt(pi)/5) n sigma12^2 sqrt(T/mbar)
    const double n = N_ / (L_ * L_ * L_);
    nuH_coef_ = 16.0 * std::sqrt(M_PI) / 5.0 * n * m.sigma_ref() * m.sigma_ref() / std::sqrt(m.mbar());
    elastic_ = m.elastic();
    rebuild();
    forces_setup();  // v holds the full-step initial velocities: kinetic sums of v itself
    v_offset_ = 0.0;
    finalize(0.0, kernels::kStepNone);
    energy0_ = total_energy();
    contacts_at_start_.assign(S_ * S_, 0.0);
    refuse_overlapping_start();
  }

  /// A given initial state (the constructor from a Snapshot) whose largest overlap delta/sigma12
  /// already exceeds the run's limit would only blow up at the first step: refused as bad input,
  /// with the pair and the limit. Smaller overlaps (a state taken from a soft run) are contacts.
  void refuse_overlapping_start() const {
    if (!(min_gap() < 0.0)) return;  // the generator's states: no pair closer than contact
    int pi = -1, pj = -1;
    const double overlap = worst_pair(pi, pj), limit = scene_.engine.overlap_limit * target_overlap_;
    if (pi >= 0 && overlap > limit)
      throw core::InputError("soft engine: the initial state overlaps: particles " + std::to_string(pi) + " and " +
                             std::to_string(pj) + " at delta/sigma12 = " + core::format_number(overlap) + ", beyond the limit " +
                             core::format_number(limit) + " (engine.overlap_limit x engine.overlap)");
  }

  /// Owner blocks' segments and list parts from block_totals_ (one block on devices): block t
  /// gets the same share of every class's chunks, [totals(t), totals(t + 1)) / C of them.
  void set_blocks() {
    const int P = touched_.blocks, G = touched_.groups, C = block_totals_[P];
    list_.seg_chunks.assign(G * P + 1, C);
    for (int g = 0; g < G; ++g) {
      const int c0 = class_chunks_[g], c1 = class_chunks_[g + 1];
      for (int t = 0; t < P; ++t)
        list_.seg_chunks[g * P + t] =
            c0 + static_cast<int>(std::lround(static_cast<double>(block_totals_[t]) / C * (c1 - c0)));
    }
    auto hs = Kokkos::create_mirror_view(touched_.seg);
    auto hr = Kokkos::create_mirror_view(touched_.region);
    for (int q = 0; q <= G * P; ++q) hs(q) = std::min(N_, list_.seg_chunks[q] * kernels::kPairRows);
    hr(0) = 0;
    for (int t = 0; t < P; ++t) hr(t + 1) = hr(t) + kernels::block_size(hs.data(), P, G, t);
    Kokkos::deep_copy(touched_.seg, hs);
    Kokkos::deep_copy(touched_.region, hr);
  }

  /// Owner blocks resized to the threads' measured speed since the last build (balance_blocks);
  /// at a build the touched lists start afresh, so the blocks may move. Host memory: read and
  /// reset directly.
  void balance() {
    const int P = touched_.blocks;
    if (!pending_chunks_.empty()) {
      block_totals_.swap(pending_chunks_);
      pending_chunks_.clear();
      set_blocks();
      return;
    }
    if (touched_.seconds.extent(0) == 0) return;
    exec_.fence();
    const int G = touched_.groups;
    std::vector<double> sec(P);
    std::vector<int> bounds(P + 1, 0);  // the blocks' chunk counts as they are (rounded per class)
    for (int t = 0; t < P; ++t) {
      sec[t] = touched_.seconds.data()[t * kernels::kSecondsStride];
      touched_.seconds.data()[t * kernels::kSecondsStride] = 0.0;
      bounds[t + 1] = bounds[t] + kernels::block_size(list_.seg_chunks, P, G, t);
    }
    block_totals_ = kernels::balance_blocks(bounds, sec);
    set_blocks();
  }

  /// Bin, permute every per-particle View into bin order (the b* force accumulators are zero
  /// here, so they serve as the scratch buffers and are zeroed again), then build the list.
  void rebuild() {
    balance();
    kernels::bin_particles(exec_, x_, y_, z_, species_, S_, L_, cut_min_, bins_);
    kernels::gather3(exec_, bins_, x_, y_, z_, bx_, by_, bz_);
    rotate3(x_, y_, z_);
    kernels::gather3(exec_, bins_, vx_, vy_, vz_, bx_, by_, bz_);
    rotate3(vx_, vy_, vz_);
    kernels::gather3(exec_, bins_, ax_, ay_, az_, bx_, by_, bz_);
    rotate3(ax_, ay_, az_);
    // The bins' rank array is free once they are filled: the scratch for the integer arrays.
    kernels::gather1(exec_, bins_, species_, bins_.rank);
    std::swap(species_, bins_.rank);
    kernels::gather1(exec_, bins_, id_, bins_.rank);
    std::swap(id_, bins_.rank);
    kernels::finish_bin_order(bins_);
    kernels::build_pair_list(exec_, x_, y_, z_, species_, pairs_.cutoff, pairs_.sigma, L_, bins_,
                             skin_ / kernels::PairList<Mem>::kBuckets, list_);
    if (touched_.shared.extent(0) > 0) kernels::share_marks(exec_, list_, touched_);
    // The kept velocity sums and |v|^2 bound, exactly from every v (integrate.hpp).
    kernels::velocity_sums(exec_, vx_, vy_, vz_, species_, mass_, S_,
                           Kokkos::subview(step_sums_, std::make_pair(0u, kernels::step_sum_count(S_))));
    // b* were the permutation's scratch: they are the force accumulators, zero between steps.
    Kokkos::deep_copy(exec_, bx_, 0.0);
    Kokkos::deep_copy(exec_, by_, 0.0);
    Kokkos::deep_copy(exec_, bz_, 0.0);
    travel_ = 0.0;
    ++builds_;
  }
  void rotate3(Vec& a, Vec& b, Vec& c) {
    std::swap(a, bx_);
    std::swap(b, by_);
    std::swap(c, bz_);
  }

  /// The forces at setup (every pair, every particle; v holds full-step velocities, so the
  /// kinetic sums are those of v itself). Afterwards every particle counts as touched, so the
  /// first step kicks all of them.
  void forces_setup() {
    kernels::contact_forces(exec_, x_, y_, z_, vx_, vy_, vz_, ax_, ay_, az_, bx_, by_, bz_, species_, mass_, pairs_,
                            list_, max_overlap_, L_, dt_, S_, sums_, 0.0);
    kernels::touch_all(exec_, touched_, N_);
  }

  /// One-thread device kernel: accumulate contacts and clocks, fold the step sums (`fold`:
  /// kernels::StepFold), compute the next rescaling factor.
  void finalize(double dt, int fold) {
    scaled_ = rescale_ && !equilibrating_;
    kernels::finalize_step(small_, state_, sums_, S_, static_cast<double>(N_), T0_, nuH_coef_, dt, scaled_, step_sums_,
                           fold);
  }

  void step() {
    // Pass 1 (every particle: v <- s v when the run rescales, x <- x + v dt) and pass 2 (the
    // particles that had a force at the last step: the rest of both half-kicks, their changes of
    // the kinetic sums into the second block of step_sums_).
    const unsigned block = kernels::step_sum_count(S_);
    const auto post = Kokkos::subview(step_sums_, std::make_pair(block, 2 * block));
    if (touched_.owned) {  // both passes in one, each thread on its own block
      kernels::owned_drift_kick(exec_, x_, y_, z_, vx_, vy_, vz_, ax_, ay_, az_, species_, mass_, state_,
                                SoftState::kScale, touched_.last, touched_.last_count, touched_.seg, touched_.region,
                                touched_.seconds, touched_.blocks, touched_.groups, dt_, L_, v_offset_, S_, scaled_,
                                post);
    } else {
      kernels::drift(exec_, x_, y_, z_, vx_, vy_, vz_, state_, SoftState::kScale, dt_, L_, scaled_);
      kernels::touched_kick(exec_, x_, y_, z_, vx_, vy_, vz_, ax_, ay_, az_, species_, mass_, state_, SoftState::kScale,
                            touched_.last, touched_.last_count, touched_.last_launch, dt_, L_, v_offset_, S_, post);
    }
    Kokkos::deep_copy(step_sums_host_, step_sums_);  // the host mirror is made once, at setup
    // The largest |v|^2 is bounded by the kept bound times this step's s^2 and the touched
    // particles' new |v|^2 (finalize_step folds them alike on the device).
    const double s = step_sums_host_(kernels::step_scale_slot(S_));
    const double a = s * s * step_sums_host_(0), b = step_sums_host_(block);
    const double u2 = (a != a || b != b) ? std::numeric_limits<double>::quiet_NaN() : std::max(a, b);
    v_offset_ = 0.5 * dt_;
    ++steps_;
    // No particle moved farther than travel_ (the sum over steps of the largest |v| dt) since the
    // last rebuild: the list holds every pair within sigma_ij while 2 travel_ <= skin.
    if (!std::isfinite(u2))
      throw core::RunError("soft engine: a velocity became NaN or Inf at step " + std::to_string(steps_) + " (dt = " +
                           core::format_number(dt_) + "); the contact is too stiff for the time step or the state blew up");
    travel_ += std::sqrt(u2) * dt_;
    if (!(travel_ <= skin_))
      throw core::RunError("soft engine: a particle may have moved " + core::format_number(travel_) + " > skin " + core::format_number(skin_) +
                           " between neighbour-list rebuilds at step " + std::to_string(steps_) +
                           "; raise engine.steps_per_contact or engine.skin");
    const bool rebuilt = 2.0 * travel_ > skin_;
    if (rebuilt) rebuild();
    // a* hold the previous accelerations (they predict the dashpot velocity) and become the new
    // ones; b* accumulate the pair forces (zero before and after). Only the pairs whose gap at
    // the last build was below 2 travel_ + h can be near contact (kernels/contact.hpp). After a
    // rebuild the last touched list is stale (the particles were permuted): a* are zeroed whole.
    const int launch = kernels::contact_forces_step(exec_, x_, y_, z_, vx_, vy_, vz_, ax_, ay_, az_, bx_, by_, bz_,
                                                    species_, mass_, pairs_, list_, max_overlap_, L_, dt_, S_, sums_,
                                                    0.5 * dt_, std::sqrt(u2), travel_, touched_, rebuilt);
    finalize(dt_, rebuilt ? kernels::kStepFresh : kernels::kStepIncremental);
    // This step's touched list is the next step's last one.
    std::swap(touched_.last, touched_.next);
    std::swap(touched_.last_count, touched_.next_count);
    touched_.last_launch = launch;
    Kokkos::deep_copy(small_, touched_.next_count, 0);
  }

  std::vector<double> host_state() const {
    auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), state_);
    return std::vector<double>(h.data(), h.data() + h.extent(0));
  }
  std::vector<double> host_kick() const {
    auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), sums_);
    return std::vector<double>(h.data() + kernels::kinetic_sum_offset(S_), h.data() + h.extent(0));
  }

  double total_energy() const {
    const auto st = host_state();
    const auto ks = host_kick();
    double ke = 0;
    for (int s = 0; s < S_; ++s) ke += ks[s];
    return 0.5 * ke + st[SoftState::kEnergyElastic];
  }

  /// Checks against bad numerics (done every `check_every_` steps and at each sample).
  void check() {
    double worst;
    Kokkos::deep_copy(worst, max_overlap_);
    max_overlap_seen_ = std::max(max_overlap_seen_, worst);
    const auto st = host_state();
    const double T = st[SoftState::kT];
    if (!std::isfinite(T))
      throw core::RunError("soft engine: the temperature became NaN or Inf by step " + std::to_string(steps_));
    const double limit = scene_.engine.overlap_limit * target_overlap_;
    if (worst > limit) {
      int pi = -1, pj = -1;
      worst_pair(pi, pj);
      // A sound run's largest overlap is ~2.5 x the target (the fast tail of the impact speeds:
      // README, run time against error, 2.5-2.6 x at every overlap), and the limit scales with the
      // target, so below ~4 x the limit itself stops sound runs, whatever engine.overlap (a
      // helper's probe: overlap_limit = 1.5 stopped at 0.005, 0.001 and 0.0002 alike, each
      // message advising a lower engine.overlap).
      const std::string advice =
          scene_.engine.overlap_limit < kSoundOverlapRatio
              ? "a sound run's largest overlap is about 2.5 x engine.overlap, so engine.overlap_limit = " +
                    core::format_number(scene_.engine.overlap_limit) + " stops it: raise engine.overlap_limit (default 10)"
              : "the contacts are too soft for these speeds or a cluster is compressed (lower engine.overlap)";
      throw core::RunError("soft engine: overlap delta/sigma12 = " + core::format_number(worst) + " (" + core::format_number(worst / target_overlap_) +
                           " x the target) exceeds the limit " + core::format_number(limit) +
                           " (engine.overlap_limit x engine.overlap) by step " + std::to_string(steps_) + ", pair (" +
                           std::to_string(pi) + ", " + std::to_string(pj) + "); " + advice);
    }
    if (elastic_ && !rescale_ && !equilibrating_) {
      // Each contact leaves the integrator an energy error of random sign, ~(omega dt)^2: the
      // total wanders as a random walk in the contacts C. Measured (6 seeds each, 40 cpp of an
      // elastic gas at phi = 0.1): the largest |dE| / (T sqrt(C)) 1.3-1.6e-3 at 50 steps per contact
      // for N = 3, 10, 40 and 250 alike, ~1e-4 at 200 (so ~1/steps_per_contact^2). The limit is the
      // larger of energy_tolerance_ (1e-3 of the energy) and 5x that largest walk, 7.5e-3 (50 /
      // steps_per_contact)^2 T sqrt(C): a fixed 1e-3 stopped valid small or long runs (N = 3: 26 of
      // 30 replicates within 35 cpp; N = 250 would pass 1e-3 after ~2000 cpp), while an unstable
      // step (energy growing per contact) still passes the walk within tens of contacts.
      const double E = total_energy();
      double contacts = 0;
      for (int p = 0; p < S_ * S_; ++p) contacts += st[SoftState::kContacts + p];
      const double r = 50.0 / static_cast<double>(scene_.engine.steps_per_contact);
      const double walk = 7.5e-3 * r * r * std::sqrt(std::max(contacts, 1.0)) * T0_;
      const double limit_abs = std::max(energy_tolerance_ * std::abs(energy0_), walk);
      if (std::abs(E - energy0_) > limit_abs)
        throw core::RunError("soft engine: total energy of an elastic run drifted by " +
                             core::format_number((E - energy0_) / energy0_) + " (limit " + core::format_number(limit_abs / std::abs(energy0_)) +
                             ": the larger of " + core::format_number(energy_tolerance_) + " and 5x the integration error's random " +
                             "walk over " + core::format_number(contacts) + " contacts) by step " + std::to_string(steps_) +
                             "; raise engine.steps_per_contact");
    }
  }

  /// The pair of the list with the largest overlap delta/sigma12 (the unit of engine.overlap and
  /// of the running maximum), which it returns (host, only at start-up and on failure; pi = pj =
  /// -1 and -1 for an empty list).
  double worst_pair(int& pi, int& pj) const {
    const core::Snapshot s = snapshot();  // original order; the list is in slot order
    auto hid = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), id_);
    auto first = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), list_.first);
    auto second = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), list_.second);
    double best = -1;
    for (int p = 0; p < list_.total; ++p) {
      const int i = hid(first(p)), j = hid(second(p));
      const double sig = scene_.mixture.sigma_ij(s.species[i], s.species[j]);
      auto mi = [&](double d) { return d - L_ * std::floor(d / L_ + 0.5); };
      const double r = std::sqrt(std::pow(mi(s.x[i] - s.x[j]), 2) + std::pow(mi(s.y[i] - s.y[j]), 2) +
                                 std::pow(mi(s.z[i] - s.z[j]), 2));
      const double overlap = (sig - r) * pairs_.inv_sigma_ref;
      if (overlap > best) {
        best = overlap;
        pi = i;
        pj = j;
      }
    }
    return best;
  }

  double min_gap() const {
    return kernels::min_contact_gap(exec_, x_, y_, z_, species_, pairs_.sigma, list_, L_);
  }

  double cpp() const override { return cpp_now(); }
  double cpp_now() const {
    const auto st = host_state();
    double c = 0;
    for (int p = 0; p < S_ * S_; ++p) c += st[SoftState::kContacts + p] - contacts_at_start_[p];
    return 2.0 * c / N_;
  }

  /// Step until cpp (counted from the last reset) reaches target. Reads the state every chunk;
  /// the chunk shrinks near the target (estimated from the measured contact rate).
  void advance_counting(double target, bool /*cooling*/) {
    // the stepping wall time counts on every exit, a stop (no contact, a failed check, an
    // interrupt) included: particle_steps_per_second of a stopped run divided by ~0 before
    struct WallClock {
      double& total;
      std::chrono::steady_clock::time_point t0 = std::chrono::steady_clock::now();
      ~WallClock() { total += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); }
    } clock{wall_};
    double cpp = cpp_now();
    std::uint64_t since = 0;
    // cpp per step: the last call's measured rate, and before any the dilute-gas estimate (a
    // lower bound, chi_ij >= 1). A call that started from no estimate stepped check_every_ (200)
    // steps before its first look, so with stiff-step settings (engine.overlap = 0.1, 10 steps per
    // contact: 200 steps ~ 8 cpp at N = 228) every record overshot its cpp by that much.
    double rate = rate_ > 0 ? rate_ : 2.0 * dilute_contacts_per_step() / N_;
    const std::uint64_t start_steps = steps_;
    const double start_cpp = cpp;
    while (cpp < target) {
      std::uint64_t chunk = check_every_;
      if (rate > 0) {
        const double need = (target - cpp) / rate;
        chunk = static_cast<std::uint64_t>(std::max(1.0, std::min(static_cast<double>(check_every_), 0.9 * need)));
      }
      // The stop flag is read after every step (one relaxed load beside a step's kernel
      // launches; it does not wait for the device): at N = 1e7 on a CPU a chunk of
      // check_every_ steps takes ~10 s, too long to wait for Ctrl-C or a batch system's SIGTERM.
      std::uint64_t done = 0;
      while (done < chunk) {
        step();
        ++done;
        if (core::interrupted()) break;
      }
      since += done;
      check();
      cpp = cpp_now();
      if (steps_ > start_steps && cpp > start_cpp) rate = rate_ = (cpp - start_cpp) / static_cast<double>(steps_ - start_steps);
      if (since > stall_steps_ && cpp == start_cpp) no_contact(since);
      if (cpp < target && core::interrupted()) core::throw_interrupted(cpp, equilibrating_);
    }
  }

  /// Contacts per step of a dilute gas (chi_ij = 1) of this composition at the temperature of
  /// the integrated velocities: 1/2 sum_ij N_i n_j sigma_ij^2 sqrt(8 pi T (1/m_i + 1/m_j)) dt.
  /// A lower bound on the Enskog rate (chi_ij >= 1), so the expected contacts are at least this.
  double dilute_contacts_per_step() const {
    double T = host_state()[SoftState::kT];
    if (!(T > 0) || !std::isfinite(T)) T = T0_;
    return dilute_contacts_per_step(T);
  }
  /// The same at temperature T.
  double dilute_contacts_per_step(double T) const {
    const auto& m = scene_.mixture;
    const double V = L_ * L_ * L_;
    double rate = 0;
    for (int a = 0; a < S_; ++a)
      for (int b = 0; b < S_; ++b) {
        const double sab = m.sigma_ij(a, b);
        rate += 0.5 * counts_[a] * (counts_[b] / V) * sab * sab *
                std::sqrt(8.0 * M_PI * T * (1.0 / m.mass[a] + 1.0 / m.mass[b]));
      }
    return rate * dt_;
  }

  /// No contact in `since` steps: a gas that does not collide where a dilute gas of its density
  /// and temperature would have had at least 20 contacts (probability e^-20 of none), else a run
  /// too slow to go on, with the steps a collision takes.
  [[noreturn]] void no_contact(std::uint64_t since) const {
    const double per_step = dilute_contacts_per_step();
    const double expected = per_step * static_cast<double>(since);
    if (expected >= 20.0)
      throw core::RunError("soft engine: no contact in " + std::to_string(since) + " steps, where a dilute gas of " +
                           "this density and temperature would have had " + core::format_number(expected) +
                           ": the gas does not collide (its velocities vanished?)");
    throw core::RunError("soft engine: no contact in " + std::to_string(since) + " steps: a collision takes about " +
                         core::format_number(1.0 / per_step) + " steps here (dilute-gas estimate at dt = " + core::format_number(dt_) +
                         ", engine.overlap = " + core::format_number(scene_.engine.overlap) + ", mixture.phi = " +
                         core::format_number(scene_.mixture.phi) + "), about " + core::format_number(0.5 * N_ / per_step) +
                         " steps per cpp; raise engine.overlap (steps per collision scale as 1/overlap), lower " +
                         "engine.steps_per_contact or raise mixture.phi");
  }

  void equilibrate() {
    equilibrated_ = true;
    const double cpp_eq = scene_.run.equilibrate_cpp;
    if (cpp_eq <= 0) return;
    // Elastic: no damping during equilibration.
    Kokkos::deep_copy(pairs_.gamma, 0.0);
    equilibrating_ = true;
    advance_counting(cpp_eq, false);
    equilibrating_ = false;
    auto hg = Kokkos::create_mirror_view(pairs_.gamma);
    for (int a = 0; a < S_; ++a)
      for (int b = 0; b < S_; ++b) hg(a, b) = gamma_cooling_[a * S_ + b];
    Kokkos::deep_copy(pairs_.gamma, hg);
    // Restart the counters and clocks: cooling starts now.
    const auto st = host_state();
    for (int p = 0; p < S_ * S_; ++p) contacts_at_start_[p] = st[SoftState::kContacts + p];
    steps_at_start_ = steps_;
    auto h = Kokkos::create_mirror_view(state_);
    Kokkos::deep_copy(h, state_);
    h(SoftState::kTau) = 0;
    h(SoftState::kTimeUnscaled) = 0;
    h(SoftState::kLnRatio) = 0.0;  // the unscaled temperature restarts from the current one
    Kokkos::deep_copy(state_, h);
  }

  ExecSpace exec_;
  Small small_;
  core::Scene scene_;
  core::BoxCount box_;
  int S_ = 1, N_ = 0;
  double L_ = 0, T0_ = 1, k_ = 0, dt_ = 0, skin_ = 0, cut_min_ = 0, target_overlap_ = 0, nuH_coef_ = 0;
  /// Below this engine.overlap_limit the limit, not the contacts, stops sound runs (check()).
  static constexpr double kSoundOverlapRatio = 4.0;
  /// The largest overlap of any pair at its rms speed, in units of its own contact distance.
  static constexpr double kMaxPairOverlap = 0.1;
  bool rescale_ = true, elastic_ = false, equilibrated_ = false, equilibrating_ = false;
  bool scaled_ = false;  ///< the last finalize may have set a rescaling factor != 1
  std::vector<double> counts_, gamma_cooling_, contacts_at_start_;
  Vec x_, y_, z_, vx_, vy_, vz_, ax_, ay_, az_, bx_, by_, bz_, mass_, state_, sums_;
  Kokkos::View<int*, Mem> species_, id_;
  double v_offset_ = 0;
  double travel_ = 0;    ///< bound on any particle's displacement since the last rebuild  ///< velocity Views hold the full-step velocity minus a v_offset_
  Kokkos::View<double, Mem> max_overlap_;
  // mode_record's device vectors and sums (made on first use; mode_record is const).
  mutable kernels::ModeVectors<Mem> mode_vectors_;
  mutable std::vector<analysis::WaveVector> mode_vectors_host_;
  mutable Vec mode_sums_;
  kernels::PairTables<Mem> pairs_;
  kernels::CellBins<Mem> bins_;
  kernels::PairList<Mem> list_;
  kernels::StepPath path_ = kernels::StepPath::kAuto;
  std::vector<int> pending_chunks_;  ///< set_owner_block_chunks, taken at the next build
  std::vector<int> block_totals_;    ///< owner_block_chunks()
  std::vector<int> class_of_;        ///< size class of each species (kernels::size_classes)
  std::vector<int> class_chunks_;    ///< owner blocks: the first chunk of each size class (+ the count)
  kernels::TouchedLists<Mem> touched_;
  Vec step_sums_;  ///< the kept velocity-sum block, touched_kick's block, the scale slot
  typename Vec::HostMirror step_sums_host_;
  std::uint64_t steps_ = 0, builds_ = 0;
  std::uint64_t steps_at_start_ = 0;  ///< steps_ when cooling started (after the equilibration)
  std::uint64_t check_every_ = 200, stall_steps_ = 10000000;
  double max_overlap_seen_ = 0, wall_ = 0, energy0_ = 0, energy_tolerance_ = 1e-3;
  double rate_ = 0;  ///< cpp per step measured by the last advance (advance_counting)
};

}  // namespace granmix::engine
