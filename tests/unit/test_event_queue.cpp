// The event engine's calendar queue (include/granmix/engine/event_queue.hpp) against an ordered
// std::set of (key, index) on random workloads shaped like the engine's: pop the smallest key,
// give it a later one, move other particles' keys. Every top() must equal the set's first element
// exactly (no tolerance: the queue is an exact priority queue, ties resolved by the smaller index).
#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <set>
#include <string>
#include <utility>

#include "granmix/engine/event_queue.hpp"
#include "granmix/physics/hard_sphere.hpp"

using granmix::engine::CalendarQueue;
using granmix::physics::kNever;

namespace {

/// The queue beside a reference ordered set.
struct Checked {
  CalendarQueue q;
  std::set<std::pair<double, std::int32_t>> ref;
  std::vector<double> key;

  explicit Checked(const std::vector<double>& keys) : key(keys) {
    q.assign(static_cast<std::int32_t>(keys.size()));
    for (std::size_t i = 0; i < keys.size(); ++i) {
      q.key_ref(static_cast<std::int32_t>(i)) = keys[i];
      ref.insert({keys[i], static_cast<std::int32_t>(i)});
    }
    q.rebuild();
  }
  void update(std::int32_t i, double t) {
    ref.erase({key[i], i});
    key[i] = t;
    ref.insert({t, i});
    q.update(i, t);
  }
  /// top() equals the reference's smallest (key, index); returns it.
  std::int32_t top() {
    const std::int32_t i = q.top();
    EXPECT_EQ(i, ref.begin()->second);
    EXPECT_EQ(q.key(i), ref.begin()->first);
    return i;
  }
};

/// n keys drawn from the exponential distribution of mean 1 (the engine's event delays).
std::vector<double> exponential_keys(std::mt19937_64& rng, std::int32_t n) {
  std::exponential_distribution<double> ex(1.0);
  std::vector<double> keys(static_cast<std::size_t>(n));
  for (auto& k : keys) k = ex(rng);
  return keys;
}

/// The engine's pattern: events in time order; each pop gives the popped particle a key
/// `delay()` ahead of now and, with probability p_other, a random other particle one too.
template <class Delay>
void run_workload(Checked& c, std::mt19937_64& rng, int pops, double p_other, Delay delay, int* mismatches) {
  std::uniform_int_distribution<std::int32_t> pick(0, static_cast<std::int32_t>(c.key.size()) - 1);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int e = 0; e < pops; ++e) {
    const std::int32_t i = c.q.top();
    if (i != c.ref.begin()->second || c.q.key(i) != c.ref.begin()->first) {
      ++*mismatches;
      return;
    }
    const double now = c.q.key(i);
    c.update(i, now + delay());
    if (u(rng) < p_other) c.update(pick(rng), now + delay());
  }
}

}  // namespace

TEST(CalendarQueue, MatchesOrderedSetOnEngineLikeWorkload) {
  std::mt19937_64 rng(12345);
  const std::int32_t n = 5000;
  std::exponential_distribution<double> ex(1.0);
  Checked c(exponential_keys(rng, n));
  int bad = 0;
  run_workload(c, rng, 200000, 0.6, [&] { return ex(rng); }, &bad);
  EXPECT_EQ(bad, 0);
  // a rebuild in the middle of a run (the engine's rescale and resort) changes nothing
  c.q.rebuild();
  run_workload(c, rng, 50000, 0.6, [&] { return ex(rng); }, &bad);
  EXPECT_EQ(bad, 0);
}

TEST(CalendarQueue, KeysBeforeTheLastPopped) {
  // not the engine's pattern (it never schedules before now), but a priority queue must allow it;
  // such keys go into the current bucket (the rebuild's rounding of the bucket start can do the
  // same to a key at the boundary)
  std::mt19937_64 rng(2024);
  const std::int32_t n = 3000;
  std::exponential_distribution<double> ex(1.0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Checked c(exponential_keys(rng, n));
  int bad = 0;
  run_workload(c, rng, 50000, 0.5, [&] { return u(rng) < 0.05 ? -5.0 * ex(rng) / n : ex(rng); }, &bad);
  EXPECT_EQ(bad, 0);
}

TEST(CalendarQueue, TiesResolveBySmallerIndex) {
  // keys on a coarse lattice: many exact ties, within a bucket and across rebuilds; at sizes on
  // both sides of CalendarQueue::kSmallN (3 and 6 keys per bucket)
  for (const std::int32_t n : {1000, 3000}) {
    std::mt19937_64 rng(7);
    std::uniform_int_distribution<int> d(0, 3);
    std::vector<double> keys(n);
    for (auto& k : keys) k = 0.25 * d(rng);
    Checked c(keys);
    int bad = 0;
    run_workload(c, rng, 50000, 0.5, [&] { return 0.25 * d(rng); }, &bad);
    EXPECT_EQ(bad, 0) << "n = " << n;
  }
}

TEST(CalendarQueue, FollowsARateThatChangesByOrdersOfMagnitude) {
  // a cooling run without rescaling: delays grow 1000-fold over the run, so the width set at the
  // rebuild becomes 1000x too small; the revolution check must retune it (and stay exact)
  std::mt19937_64 rng(99);
  const std::int32_t n = 4000;
  std::exponential_distribution<double> ex(1.0);
  Checked c(exponential_keys(rng, n));
  const double w0 = c.q.width();
  double scale = 1.0;
  int bad = 0;
  for (int block = 0; block < 30; ++block) {
    run_workload(c, rng, 20000, 0.5, [&] { return scale * ex(rng); }, &bad);
    scale *= 1.26;  // 1.26^30 = 1e3
  }
  EXPECT_EQ(bad, 0);
  EXPECT_GT(c.q.width(), 100.0 * w0);  // retuned (w follows the delays' scale within 4x per check)
}

TEST(CalendarQueue, FarKeysAndNeverKeys) {
  // keys far beyond the window (overflow, a jump over an empty window) and "never" keys, at
  // sizes on both sides of CalendarQueue::kSmallN
  for (const std::int32_t n : {300, 3000}) {
    SCOPED_TRACE("n = " + std::to_string(n));
    std::mt19937_64 rng(3);
    std::exponential_distribution<double> ex(1.0);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::vector<double> keys(n);
    for (auto& k : keys) k = u(rng) < 0.1 ? kNever : ex(rng);
    Checked c(keys);
    int bad = 0;
    run_workload(c, rng, 20000, 0.5,
                 [&] {
                   const double r = u(rng);
                   return r < 0.02 ? 1e6 * ex(rng) : (r < 0.05 ? kNever : ex(rng));
                 },
                 &bad);
    EXPECT_EQ(bad, 0);
    // every finite key moved far ahead: the window is empty and top() jumps to the smallest
    const double now = c.key[c.top()];
    for (std::int32_t i = 0; i < n; ++i)
      if (c.key[i] < kNever) c.update(i, now + 1e9 + ex(rng));
    c.top();
    // only "never" keys: the smallest index among them
    for (std::int32_t i = 0; i < n; ++i) c.update(i, kNever);
    EXPECT_EQ(c.top(), 0);
    c.update(5, 1.0);  // an event again, before the others' "never"
    EXPECT_EQ(c.top(), 5);
  }
}

TEST(CalendarQueue, WidthFollowsTheBulkNotAFarTenth) {
  // One species 1e8 times heavier (event engine, m1/m2 = 1e8): 10 % of the keys (its crossings)
  // lie ~1e6 later than the rest (exponential, mean 1). The plain mean of the keys (1e5) set a
  // width that put every near key in one bucket (each top() scanned them all: 2.3e5 instead of
  // 7.3e5 collisions/s). The width must follow the near 90 %: per_bucket x mean / n = 3 x 1 / 1800
  // = 1.7e-3 here (n = 2000 <= kSmallN: 3 keys per bucket); the heavy-tailed mean gives 3e2.
  // Bound 1e-2: 6x above the target (the sampled median's scatter is a few per cent), 4 orders
  // below the old width. Then the usual exactness check on a workload with such keys.
  std::mt19937_64 rng(5);
  const std::int32_t n = 2000;
  std::exponential_distribution<double> ex(1.0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<double> keys(n);
  for (auto& k : keys) k = u(rng) < 0.1 ? 1e6 * (1.0 + ex(rng)) : ex(rng);
  Checked c(keys);
  EXPECT_LT(c.q.width(), 1e-2);
  EXPECT_GT(c.q.width(), 1e-4);
  int bad = 0;
  run_workload(c, rng, 20000, 0.5, [&] { return u(rng) < 0.1 ? 1e6 * (1.0 + ex(rng)) : ex(rng); }, &bad);
  EXPECT_EQ(bad, 0);
}
