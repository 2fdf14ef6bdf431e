// GIVEN the E2E alive-counter checker WHEN streams with losses, repetitions and reorderings
// arrive THEN each frame gets the right verdict, and over any stream every counter sent is
// accounted exactly once: accepted, reordered or lost.
#include <doctest/doctest.h>

#include <cstdlib>
#include <random>
#include <set>
#include <vector>

#include "wbc/drivers/e2e.hpp"

using wbc::drivers::SequenceChecker;
using wbc::drivers::SequenceVerdict;

TEST_CASE("GIVEN a fresh checker WHEN frames come in order THEN first, then next; across the 255->0 wrap too") {
  SequenceChecker c;
  CHECK(c.check(250).verdict == SequenceVerdict::kFirst);
  for (int k = 251; k < 260; ++k) {
    const auto r = c.check(static_cast<std::uint8_t>(k));
    CHECK(r.verdict == SequenceVerdict::kNext);
    CHECK(r.newly_lost == 0);
  }
}

TEST_CASE("GIVEN a stream WHEN a frame is repeated, skipped, or arrives late THEN repeated / after-gap / reordered, losses final after the window") {
  SequenceChecker c;
  c.check(10);
  c.check(11);
  CHECK(c.check(11).verdict == SequenceVerdict::kRepeated);
  CHECK(c.check(10).verdict == SequenceVerdict::kRepeated);
  auto r = c.check(13);  // 12 missing so far
  CHECK(r.verdict == SequenceVerdict::kAfterGap);
  CHECK(r.gap == 1);
  CHECK(r.newly_lost == 0);
  CHECK(c.check(12).verdict == SequenceVerdict::kReordered);  // late, inside the window: not lost
  CHECK(c.check(12).verdict == SequenceVerdict::kRepeated);
  r = c.check(15);  // 14 missing
  CHECK(r.newly_lost == 0);
  std::uint32_t lost = 0;
  for (int k = 16; k <= 19; ++k) lost += c.check(static_cast<std::uint8_t>(k)).newly_lost;
  CHECK(lost == 1);  // 14 left the window unseen
  CHECK(c.check(14).verdict == SequenceVerdict::kTooOld);
}

TEST_CASE("GIVEN a jump larger than the window WHEN it arrives THEN every skipped counter is lost at once or on leaving the window") {
  SequenceChecker c;
  c.check(0);
  const auto r = c.check(10);
  CHECK(r.verdict == SequenceVerdict::kAfterGap);
  CHECK(r.gap == 9);
  std::uint32_t lost = r.newly_lost;
  for (int k = 11; k < 20; ++k) lost += c.check(static_cast<std::uint8_t>(k)).newly_lost;
  CHECK(lost == 9);
}

TEST_CASE("GIVEN a sender that restarted its counter WHEN three too-old frames arrive THEN the checker follows the new sequence") {
  SequenceChecker c;
  for (int k = 100; k < 110; ++k) c.check(static_cast<std::uint8_t>(k));
  CHECK(c.check(3).verdict == SequenceVerdict::kTooOld);
  CHECK(c.check(4).verdict == SequenceVerdict::kTooOld);
  CHECK(c.check(5).verdict == SequenceVerdict::kTooOld);
  CHECK(c.check(6).verdict == SequenceVerdict::kFirst);
  CHECK(c.check(7).verdict == SequenceVerdict::kNext);
}

TEST_CASE("GIVEN a timeout and resync WHEN the sender resumes THEN its next frame is accepted and the gap counted lost") {
  SequenceChecker c;
  for (int k = 0; k < 10; ++k) c.check(static_cast<std::uint8_t>(k));
  c.resync();
  const auto r = c.check(15);
  CHECK(r.verdict == SequenceVerdict::kFirst);
  CHECK(r.newly_lost == 5);  // 10..14
  CHECK(c.check(16).verdict == SequenceVerdict::kNext);
  c.reset();
  const auto s = c.check(200);
  CHECK(s.verdict == SequenceVerdict::kFirst);
  CHECK(s.newly_lost == 0);  // after reset there is no history to count against
}

TEST_CASE("GIVEN random streams with drops, duplicates and adjacent swaps WHEN checked THEN each counter is accepted, reordered or lost exactly once") {
  std::mt19937 rng(2024);
  for (int trial = 0; trial < 500; ++trial) {
    const int n = 50 + static_cast<int>(rng() % 400);
    const int start = static_cast<int>(rng() % 256);
    std::vector<int> wire;
    for (int k = 0; k < n; ++k) {
      const unsigned roll = rng() % 100;
      if (roll < 8 && k > 0) continue;  // dropped (the first always arrives)
      wire.push_back(k);
      if (roll >= 92) wire.push_back(k);  // duplicated
    }
    // adjacent swaps of distinct counters less than a window apart (reordering by one position)
    for (std::size_t i = 1; i + 1 < wire.size(); ++i) {
      if (rng() % 100 < 5 && wire[i] != wire[i + 1] && std::abs(wire[i + 1] - wire[i]) < SequenceChecker::kWindow) {
        std::swap(wire[i], wire[i + 1]);
        ++i;  // each frame moves by one position at most
      }
    }
    SequenceChecker c;
    std::uint64_t accepted = 0, reordered = 0, repeated = 0, lost = 0, too_old = 0;
    std::set<int> delivered;
    int highest = -1;
    for (int k : wire) {
      const auto r = c.check(static_cast<std::uint8_t>(start + k));
      lost += r.newly_lost;
      switch (r.verdict) {
        case SequenceVerdict::kFirst:
        case SequenceVerdict::kNext:
        case SequenceVerdict::kAfterGap:
          ++accepted;
          REQUIRE(k > highest);  // only ever forward
          highest = k;
          break;
        case SequenceVerdict::kReordered: ++reordered; break;
        case SequenceVerdict::kRepeated: ++repeated; break;
        case SequenceVerdict::kTooOld: ++too_old; break;
      }
      delivered.insert(k);
    }
    // Flush the window: more counters after the last one, then count only the stream's own.
    for (int k = n; k < n + SequenceChecker::kWindow; ++k) lost += c.check(static_cast<std::uint8_t>(start + k)).newly_lost;
    const std::uint64_t distinct_delivered = delivered.size();
    CAPTURE(trial);
    CHECK(too_old == 0);  // adjacent swaps stay inside the window
    CHECK(repeated == wire.size() - distinct_delivered);
    CHECK(accepted + reordered == distinct_delivered);
    CHECK(lost == static_cast<std::uint64_t>(n) - distinct_delivered);  // every counter never delivered
  }
}
