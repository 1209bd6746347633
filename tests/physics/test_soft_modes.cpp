// The soft engine's on-device mode record (SoftEngine::mode_record) against the host route
// ModeRecorder::record(engine.snapshot()) for the same state, on every enabled backend: right after
// setup (full-step velocities stored) and after some steps (half-step velocities stored, completed
// with the accelerations), with rescaling on and a neighbour-list rebuild in between (particles
// permuted on the device).
#include <gtest/gtest.h>

#include <cmath>
#include <complex>

#include "granmix/analysis/spectra.hpp"
#include "granmix/engine/soft_impl.hpp"
#include "test_backend.hpp"

namespace {
using granmix::analysis::ModeRecord;
using granmix::analysis::ModeRecorder;
using granmix::engine::SoftEngine;

// Tolerance: both routes sum the same terms in different orders (device chunks against host
// blocks; phases from sin/cos against the host's polynomial, each a few ulp). The mode sums'
// round-off is ~eps sqrt(N) relative to their random-phase size (~1e-14 at N = 2000), so the
// spectra (|p|^2 / norm, order 1 per shell) and w (order 1) agree to ~1e-13: checked to 1e-12,
// relative for the shell spectra and T, norm, absolute for w (whose rms is 1).
void expect_same(const ModeRecord& dev, const ModeRecord& host) {
  const double tol = 1e-12;
  EXPECT_DOUBLE_EQ(dev.time, host.time);
  EXPECT_DOUBLE_EQ(dev.cpp, host.cpp);
  EXPECT_DOUBLE_EQ(dev.tau, host.tau);
  EXPECT_NEAR(dev.T, host.T, tol * host.T);
  EXPECT_NEAR(dev.norm, host.norm, tol * host.norm);
  ASSERT_EQ(dev.E_perp.size(), host.E_perp.size());
  ASSERT_EQ(dev.E_par.size(), host.E_par.size());
  ASSERT_EQ(dev.E_density.size(), host.E_density.size());
  ASSERT_EQ(dev.w_perp.size(), host.w_perp.size());
  for (std::size_t i = 0; i < host.E_perp.size(); ++i) {
    EXPECT_NEAR(dev.E_perp[i], host.E_perp[i], tol * host.E_perp[i]) << "shell " << i;
    EXPECT_NEAR(dev.E_par[i], host.E_par[i], tol * host.E_par[i]) << "shell " << i;
    EXPECT_NEAR(dev.E_density[i], host.E_density[i], tol * host.E_density[i]) << "shell " << i;
  }
  for (std::size_t q = 0; q < host.w_perp.size(); ++q) EXPECT_LT(std::abs(dev.w_perp[q] - host.w_perp[q]), tol) << q;
}
}  // namespace

TEST(SoftModes, DeviceRecordEqualsSnapshotRecord) {
  granmix::core::Scene sc;
  sc.mixture = granmix::core::Mixture::binary(0.5, 4.0, 2.0, 0.2, 0.8, 0.9, 0.85);
  sc.engine.kind = "soft";
  sc.engine.steps_per_contact = 20;
  sc.run.rescale = true;
  const auto box = granmix::core::box_for_count(sc.mixture, 2000);
  SoftEngine<TestExecSpace> e(sc, box, 17);
  const ModeRecorder rec(6, box.L, box.N);
  expect_same(e.mode_record(rec), rec.record(e.snapshot()));  // v_offset = 0
  e.step_n(400);
  EXPECT_GE(e.stats().list_builds, 2u);  // a rebuild permuted the particles
  const ModeRecord dev = e.mode_record(rec);
  const ModeRecord host = rec.record(e.snapshot());
  expect_same(dev, host);
  EXPECT_GT(dev.cpp, 0.0);  // the gas collided: the state is not the initial one
  // A second call on the same state (cached device vectors) gives the same record.
  const ModeRecord again = e.mode_record(rec);
  for (std::size_t i = 0; i < dev.E_perp.size(); ++i) EXPECT_EQ(again.E_perp[i], dev.E_perp[i]);
  // Another recorder (other vectors) is honoured, and a mismatched one refused.
  const ModeRecorder rec2(2, box.L, box.N);
  expect_same(e.mode_record(rec2), rec2.record(e.snapshot()));
  EXPECT_THROW(e.mode_record(ModeRecorder(2, box.L, box.N + 1)), granmix::core::InputError);
}
