#pragma once
/// Receiver side of the E2E alive counter (8 bits, +1 per frame, wrapping). Classifies each
/// frame that passed its CRC as new, repeated, reordered or too old, and counts the counters
/// that never arrived. Pure, O(1), no allocation.
///
/// The checker remembers which of the last kWindow counters it has seen. A counter that falls
/// out of that window unseen is counted lost; one that arrives late but inside the window is a
/// reordering (never a loss as well). A jump of 128 or more, or a long silence, cannot be told
/// from an old frame, so the owner calls resync() after a timeout (the next frame is accepted
/// and the gap to the history counted lost) and the checker forgets its history by itself
/// after kResyncAfterOld consecutive "too old" frames (the sender restarted its counter).
#include <cstdint>

namespace wbc::drivers {

enum class SequenceVerdict : std::uint8_t {
  kFirst = 0,      ///< first frame after construction or resync(): accepted
  kNext = 1,       ///< counter = last + 1: accepted
  kAfterGap = 2,   ///< counter = last + 1 + gap (gap >= 1 frames missing so far): accepted
  kRepeated = 3,   ///< a counter already seen: rejected (duplicate / repetition)
  kReordered = 4,  ///< an older counter not seen yet, inside the window: rejected as fresh data
  kTooOld = 5,     ///< older than the window (or a backward jump): rejected
};

constexpr bool isAccepted(SequenceVerdict v) {
  return v == SequenceVerdict::kFirst || v == SequenceVerdict::kNext || v == SequenceVerdict::kAfterGap;
}

class SequenceChecker {
 public:
  static constexpr int kWindow = 4;  ///< counters remembered, newest included
  static constexpr int kResyncAfterOld = 3;

  struct Result {
    SequenceVerdict verdict = SequenceVerdict::kFirst;
    std::uint8_t gap = 0;        ///< kAfterGap: counters skipped by this frame
    std::uint8_t newly_lost = 0; ///< counters that just left the window unseen: count them lost
  };

  Result check(std::uint8_t counter) {
    Result r;
    if (!synced_) {
      if (have_history_) {
        // Back after a timeout: whatever the window still missed, and every counter between
        // the last one seen and this one, never arrived.
        r.newly_lost = unseenInWindow();
        const auto gap = static_cast<std::int8_t>(static_cast<std::uint8_t>(counter - newest_));
        if (gap > 1) r.newly_lost = static_cast<std::uint8_t>(r.newly_lost + (gap - 1));
      }
      synced_ = true;
      have_history_ = true;
      newest_ = counter;
      seen_ = kWindowMask;  // counters before the first one are not ours to count lost
      old_in_a_row_ = 0;
      r.verdict = SequenceVerdict::kFirst;
      return r;
    }
    const auto delta = static_cast<std::int8_t>(static_cast<std::uint8_t>(counter - newest_));
    if (delta > 0) {
      const int d = delta;
      // Bits shifted past the window unseen are final losses.
      for (int i = kWindow - d; i < kWindow; ++i) {
        if (i >= 0 && (seen_ & (1u << i)) == 0) ++r.newly_lost;
      }
      if (d > kWindow) r.newly_lost = static_cast<std::uint8_t>(r.newly_lost + (d - kWindow));
      seen_ = d >= 32 ? 0u : (seen_ << d);
      seen_ = (seen_ | 1u) & kWindowMask;
      newest_ = counter;
      old_in_a_row_ = 0;
      r.verdict = d == 1 ? SequenceVerdict::kNext : SequenceVerdict::kAfterGap;
      r.gap = static_cast<std::uint8_t>(d - 1);
      return r;
    }
    const int age = -static_cast<int>(delta);  // 0 = same as newest
    if (age < kWindow && (seen_ & (1u << age)) != 0) {
      old_in_a_row_ = 0;
      r.verdict = SequenceVerdict::kRepeated;
      return r;
    }
    if (age < kWindow) {
      seen_ |= 1u << age;
      old_in_a_row_ = 0;
      r.verdict = SequenceVerdict::kReordered;
      return r;
    }
    r.verdict = SequenceVerdict::kTooOld;
    if (++old_in_a_row_ >= kResyncAfterOld) {
      synced_ = false;  // the sender restarted its counter: the history says nothing any more
      have_history_ = false;
    }
    return r;
  }

  /// After a timeout: the next frame is accepted whatever its counter (kFirst); the counters
  /// it skipped relative to the history (less than 128) are then reported lost.
  void resync() {
    synced_ = false;
    old_in_a_row_ = 0;
  }
  /// Forget everything (activation).
  void reset() {
    synced_ = false;
    have_history_ = false;
    seen_ = 0;
    old_in_a_row_ = 0;
  }

  bool synced() const { return synced_; }
  std::uint8_t newest() const { return newest_; }

 private:
  static constexpr std::uint32_t kWindowMask = (1u << kWindow) - 1u;
  std::uint8_t unseenInWindow() const {
    std::uint8_t n = 0;
    for (int i = 0; i < kWindow; ++i)
      if ((seen_ & (1u << i)) == 0) ++n;
    return n;
  }

  bool synced_ = false;
  bool have_history_ = false;
  std::uint8_t newest_ = 0;
  std::uint32_t seen_ = 0;  ///< bit i: counter newest_ - i was seen
  int old_in_a_row_ = 0;
};

}  // namespace wbc::drivers
