#pragma once
/// \file event_queue.hpp
/// The event engine's priority queue: one key (the time of its next event) per particle, the
/// smallest key first. A calendar queue (R. Brown, Commun. ACM 31, 1220 (1988); for event-driven
/// MD: G. Paul, J. Comput. Phys. 221, 615 (2007)): keys fall into buckets of width w by time, a
/// circular array of nb buckets covers the window [cur w, (cur + nb) w) ahead of the current
/// bucket `cur`, and keys beyond it wait in an overflow list that is redistributed once per
/// revolution of the window. Every update is O(1) (unlink from one doubly linked bucket list, link
/// into another); the smallest key is found by a scan of the current bucket, which holds about
/// per_bucket() keys. The binary heap it replaces sifted through log2 N levels per update, at
/// random places of a 12 N-byte array.
///
/// Exact: top() returns the particle with the smallest key, ties resolved by the smaller particle
/// index (so the order of events does not depend on the bucket width or on the insertion order).
/// Memory: 16 bytes per particle plus 4 bytes per bucket (nb: the power of two at or above N/2).
///
/// Width: rebuild() sets w from the keys' spread (keys ahead of the smallest are roughly
/// exponential, so about n w / mean(key - min) keys fall in the front bucket), and every revolution
/// checks the measured keys per bucket: outside [per_bucket() / 4, 4 per_bucket()] it rebuilds
/// with the measured rate (a run without rescaling slows down as it cools).
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include "granmix/core/huge_pages.hpp"

namespace granmix::engine {

class CalendarQueue {
 public:
  /// Target mean number of keys per bucket at the front (per_bucket()). With nb ~ N/2 buckets
  /// the window spans about nb kPerBucket / N = kPerBucket / 2 mean key spreads, and every key
  /// set beyond it goes through the overflow list, whose walk once per revolution chases one node
  /// after another: at 3 (a window of 1.5 spreads) 20 % of all links went there (counted in
  /// `bench_event 32000 1 60`), and perf put 2.6 % of the run in redistribute(). 6 (a window of
  /// 3 spreads: 6 % of the links) against 3, in one process (scripts/event_ab.sh HEAD, slow
  /// spells): 1.074x and 1.056x at `32000 1 40`, 1.068x and 1.057x at `256000 1 20`,
  /// 1.028-1.048x at `32000 3 40`; 8 gave 1.074x and 1.067x, 12 1.062-1.073x and 1.030-1.037x (longer
  /// bucket scans), 4 1.068x and 1.032x. In a fast spell, where the walk's loads hit, 6 gave
  /// 1.005-1.010x at 32 000 and 1.068x at 256 000 (against the build before both of the
  /// 2026-12-21 fourth session's queue and record steps). (Earlier, callgrind had
  /// counted 0.2-0.4 % more instructions at 1.5 and 6 than at 3: the walk's cost is its misses.)
  /// Where the nodes stay in cache the walk is cheap and the longer scans are not: at N = 2000, 6
  /// ran 0.967x, 0.972x and 0.978x; at 256 1.007x, 4000 1.013x, 8000 1.009x, 16 000 1.039x. So
  /// kPerBucketSmall up to kSmallN keys, kPerBucket above.
  static constexpr double kPerBucket = 6.0;
  static constexpr double kPerBucketSmall = 3.0;
  static constexpr std::int32_t kSmallN = 2048;

  /// n particles, every key +infinity; set the keys with key_ref() and call rebuild().
  void assign(std::int32_t n) {
    node_.assign(static_cast<std::size_t>(n), Node{std::numeric_limits<double>::infinity(), -1, -1});
    std::int64_t nb = 1;
    while (2 * nb < n) nb *= 2;
    nb_ = nb;
    mask_ = nb - 1;
    head_.assign(static_cast<std::size_t>(nb_) + 1, -1);
    per_bucket_ = n <= kSmallN ? kPerBucketSmall : kPerBucket;
    forget_cached();
  }
  /// The target keys per bucket for this size (kPerBucket or kPerBucketSmall).
  double per_bucket() const { return per_bucket_; }
  std::int32_t size() const { return static_cast<std::int32_t>(node_.size()); }
  /// The key of particle i (writing it is allowed only before rebuild()).
  double key(std::int32_t i) const { return node_[i].key; }
  double& key_ref(std::int32_t i) { return node_[i].key; }

  /// Relink every particle from its key, with the bucket width chosen from the keys' spread.
  ///
  /// The spread is the mean of key - kmin over the keys below 16 x its median (the median from a
  /// sample of at most 1024 keys): where a few keys lie far out the plain mean followed them. At
  /// m1/m2 = 1e8 the heavy species' crossings, ~1e4 times later than the light one's events, set
  /// a width that put every light key in one bucket, and the search scanned it all at every event
  /// (CalendarQueue::top 51 % of the run, 2.3e5 collisions/s at N = 2000 against 8.6e5 at 1e2).
  /// In a dense gas the keys are about exponential, and the cut at 16 medians (11 means) drops
  /// ~2e-5 of them: the width is the plain mean's to ~2e-4.
  void rebuild() {
    double kmin = std::numeric_limits<double>::infinity();
    for (const Node& nd : node_) kmin = std::min(kmin, nd.key);
    double cut = std::numeric_limits<double>::infinity();
    {
      std::vector<double>& sample = sample_;  // kept: rebuilds come at every resort and rebase
      sample.clear();
      const std::size_t stride = std::max<std::size_t>(1, node_.size() / 1024);
      for (std::size_t i = 0; i < node_.size(); i += stride)
        if (node_[i].key < kFinite) sample.push_back(node_[i].key - kmin);
      if (!sample.empty()) {
        auto mid = sample.begin() + static_cast<std::ptrdiff_t>(sample.size() / 2);
        std::nth_element(sample.begin(), mid, sample.end());
        if (*mid > 0.0) cut = 16.0 * *mid;
      }
    }
    double sum = 0.0;
    std::size_t n = 0;
    for (const Node& nd : node_)
      if (nd.key < kFinite && nd.key - kmin <= cut) {
        sum += nd.key - kmin;
        ++n;
      }
    double w = n > 0 ? per_bucket_ * (sum / static_cast<double>(n)) / static_cast<double>(n) : 1.0;
    relink(w, kmin);
  }

  /// The particle with the smallest key (ties: the smaller index); -1 for an empty queue.
  std::int32_t top() {
    if (top_ >= 0 || node_.empty()) return node_.empty() ? -1 : top_;
    std::int64_t empty = 0;
    for (;;) {
      const std::int32_t h = head_[static_cast<std::size_t>(cur_ & mask_)];
      if (h >= 0) {
        std::int32_t best = h, second = -1;
        double bk = node_[h].key, sk = std::numeric_limits<double>::infinity();
        for (std::int32_t j = node_[h].next; j >= 0; j = node_[j].next) {
          const double k = node_[j].key;
          if (k < bk || (k == bk && j < best)) {
            second = best;
            sk = bk;
            best = j;
            bk = k;
          } else if (k < sk) {
            second = j;
            sk = k;
          }
        }
        ++pops_;
        top_ = best;
        second_ = second;
        prefetch_ahead();
        return best;
      }
      if (++empty > nb_) {  // the whole window is empty: every key is in the overflow list
        if (jump()) return top_;
        empty = 0;
        continue;
      }
      ++cur_;
      if (cur_ == redistribute_at_) {
        if (retune()) empty = 0;
        else redistribute();
      }
    }
  }

  /// Set particle i's key to t.
  void update(std::int32_t i, double t) {
    unlink(i);
    node_[i].key = t;
    link(i);
    if (top_ >= 0) {
      if (i == top_) top_ = -1;
      else if (t < node_[top_].key || (t == node_[top_].key && i < top_)) top_ = i;
    }
  }

  /// Two int32 words per particle (word 0 or 1) of the queue's own storage, free for the caller's
  /// use until the rebuild() that must follow (rebuild() relinks every particle from its key, so
  /// the links may be overwritten meanwhile; keys are kept). The event engine keeps a resort's
  /// permutation and its inverse, and the id order of its kinetic sums, here: no transient arrays.
  std::int32_t& scratch(std::int32_t i, int word) {
    forget_cached();
    return word == 0 ? node_[i].next : node_[i].prev;
  }

  /// Start loading particle i's node (an update of i reads and writes it).
  void prefetch(std::int32_t i) const { __builtin_prefetch(&node_[static_cast<std::size_t>(i)]); }
  /// A guess at the particle after top(): the second smallest key of the bucket top() last searched
  /// (-1 if it held one key). Only a hint for prefetching: a key set meanwhile may come first.
  std::int32_t second_hint() const { return second_; }
  /// Start loading the bucket head an update to key t links into.
  void prefetch_slot(double t) const { __builtin_prefetch(&head_[static_cast<std::size_t>(slot_of(t))]); }

  double width() const { return w_; }
  std::int64_t buckets() const { return nb_; }
  std::size_t memory_bytes() const {
    return node_.capacity() * sizeof(Node) + head_.capacity() * sizeof(std::int32_t);
  }

 private:
  struct Node {
    double key;
    std::int32_t next;  ///< next particle of the same bucket list, -1 at its end
    std::int32_t prev;  ///< previous particle, or -(bucket + 1) for the first of a list
  };
  /// Keys at or above this are "never" (physics::kNever = 1e300): they stay in the overflow list.
  static constexpr double kFinite = 1e299;

  /// Bucket of key k: the slot of its absolute bucket within the window, or nb_ (overflow).
  std::int64_t slot_of(double k) const {
    const double q = k * inv_w_;
    if (!(q < static_cast<double>(cur_ + nb_))) return nb_;  // beyond the window (or NaN)
    // truncation, not std::floor (a libm call on baseline x86-64): the same after the max with
    // cur_ >= 0 (keys and cur_ are never negative; a q in (-1, 0) truncates to 0 <= cur_)
    const std::int64_t b = std::max(static_cast<std::int64_t>(q), cur_);
    return b & mask_;
  }
  void link_into(std::int32_t i, std::int64_t s) {
    Node& nd = node_[i];
    const std::int32_t h = head_[static_cast<std::size_t>(s)];
    nd.next = h;
    nd.prev = static_cast<std::int32_t>(-(s + 1));
    if (h >= 0) node_[h].prev = i;
    head_[static_cast<std::size_t>(s)] = i;
  }
  void link(std::int32_t i) { link_into(i, slot_of(node_[i].key)); }
  void unlink(std::int32_t i) {
    const Node& nd = node_[i];
    if (nd.prev >= 0) node_[nd.prev].next = nd.next;
    else head_[static_cast<std::size_t>(-nd.prev - 1)] = nd.next;
    if (nd.next >= 0) node_[nd.next].prev = nd.prev;
  }

  /// Width w, current bucket at key kmin, every particle linked afresh.
  void relink(double w, double kmin) {
    if (!(w > 0.0) || !std::isfinite(w)) w = 1.0;
    // keep absolute bucket numbers far below 2^62 (kmin / w is about the events so far)
    if (kmin < kFinite && kmin / w > 1e15) w = kmin / 1e15;
    w_ = w;
    inv_w_ = 1.0 / w;
    cur_ = kmin < kFinite ? static_cast<std::int64_t>(std::floor(std::max(kmin, 0.0) * inv_w_)) : 0;
    redistribute_at_ = cur_ + nb_;
    pops_ = 0;
    std::fill(head_.begin(), head_.end(), -1);
    for (std::int32_t i = size(); i-- > 0;) link(i);  // lists in ascending index order
    forget_cached();
  }

  /// Drops the cached top() and the look-ahead hints (their node indices mean nothing once the
  /// links are relinked, lent as scratch or resized).
  void forget_cached() {
    top_ = -1;
    ahead_bucket_ = -1;
    ahead_ = -1;
    second_ = -1;
  }

  /// The bucket after the current one: one more node of its list started loading per search, so
  /// its keys are in cache when it becomes current (the search chases its list, node after node:
  /// at N = 256 000 that chain missed on every node). Only prefetches: a node that moved to another
  /// list since leads the walk astray, never to a wrong result.
  void prefetch_ahead() {
    if (ahead_bucket_ != cur_ + 1) {
      ahead_bucket_ = cur_ + 1;
      ahead_ = head_[static_cast<std::size_t>((cur_ + 1) & mask_)];
    } else if (ahead_ >= 0) {
      ahead_ = node_[static_cast<std::size_t>(ahead_)].next;  // prefetched by the previous search
    }
    if (ahead_ >= 0) __builtin_prefetch(&node_[static_cast<std::size_t>(ahead_)]);
  }

  /// Once per revolution: keys per bucket far from per_bucket() -> relink with the measured rate.
  bool retune() {
    const double per = static_cast<double>(pops_) / static_cast<double>(nb_);
    pops_ = 0;
    if (per >= per_bucket_ / 4.0 && per <= 4.0 * per_bucket_) return false;
    const double w = w_ * per_bucket_ / std::max(per, 1.0 / static_cast<double>(nb_));
    relink(w, cur_ * w_);  // the current bucket's start: no key is below it
    return true;
  }

  /// Move the overflow keys that now fall in the window into their buckets.
  void redistribute() {
    redistribute_at_ = cur_ + nb_;
    std::int32_t j = head_[static_cast<std::size_t>(nb_)];
    while (j >= 0) {
      const std::int32_t nx = node_[j].next;
      const std::int64_t s = slot_of(node_[j].key);
      if (s != nb_) {
        unlink(j);
        link_into(j, s);
      }
      j = nx;
    }
  }

  /// Every key is in the overflow list: move the window to the smallest. Returns true (and sets
  /// top_) when the smallest key is "never", which then stays in the overflow list.
  bool jump() {
    std::int32_t best = -1;
    double bk = std::numeric_limits<double>::infinity();
    for (std::int32_t j = head_[static_cast<std::size_t>(nb_)]; j >= 0; j = node_[j].next)
      if (best < 0 || node_[j].key < bk || (node_[j].key == bk && j < best)) {
        best = j;
        bk = node_[j].key;
      }
    if (!(bk < kFinite)) {
      top_ = best;
      return true;
    }
    cur_ = static_cast<std::int64_t>(std::floor(bk * inv_w_));
    pops_ = 0;
    redistribute();
    return false;
  }

  std::vector<Node, core::HugePageAllocator<Node>> node_;  ///< read at random: huge pages where large
  std::vector<std::int32_t, core::HugePageAllocator<std::int32_t>> head_;  ///< nb_ bucket lists, then the overflow list
  std::int64_t nb_ = 1, mask_ = 0;
  std::int64_t cur_ = 0;              ///< absolute bucket number of the current bucket
  std::int64_t redistribute_at_ = 1;  ///< cur_ at the next redistribution of the overflow list
  double w_ = 1.0, inv_w_ = 1.0;
  double per_bucket_ = kPerBucket;
  std::vector<double> sample_;  ///< rebuild()'s sample of keys (at most ~1024)
  std::uint64_t pops_ = 0;  ///< top() searches since the last revolution
  std::int32_t top_ = -1;   ///< cached top(), -1 when unknown
  std::int32_t second_ = -1;  ///< second_hint()
  std::int64_t ahead_bucket_ = -1;  ///< the bucket prefetch_ahead() walks
  std::int32_t ahead_ = -1;         ///< its node prefetched last (-1: none, or the list's end)
};

}  // namespace granmix::engine
