// GIVEN the protocol's CRCs WHEN computed THEN they match the catalogue check values, a plain
// bitwise implementation, and detect every 1-, 2- and 3-bit error of a state frame.
#include <doctest/doctest.h>

#include <random>

#include "wbc/drivers/crc.hpp"

namespace {

std::uint16_t crc16Bitwise(const std::uint8_t* d, std::size_t n) {
  std::uint16_t crc = 0xFFFF;
  for (std::size_t i = 0; i < n; ++i) {
    crc = static_cast<std::uint16_t>(crc ^ (d[i] << 8));
    for (int b = 0; b < 8; ++b)
      crc = static_cast<std::uint16_t>((crc & 0x8000) != 0 ? (crc << 1) ^ 0x1021 : crc << 1);
  }
  return crc;
}

std::uint32_t crc32cBitwise(const std::uint8_t* d, std::size_t n) {
  std::uint32_t crc = 0xFFFFFFFFu;
  for (std::size_t i = 0; i < n; ++i) {
    crc ^= d[i];
    for (int b = 0; b < 8; ++b) crc = (crc & 1u) != 0 ? (crc >> 1) ^ 0x82F63B78u : crc >> 1;
  }
  return ~crc;
}

constexpr std::uint8_t kCheck[] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};

}  // namespace

TEST_CASE("GIVEN \"123456789\" WHEN hashed THEN the catalogue check values come out (also at compile time)") {
  CHECK(wbc::drivers::crc16(kCheck, 9) == 0x29B1);
  CHECK(wbc::drivers::crc32c(kCheck, 9) == 0xE3069283u);
  static_assert(wbc::drivers::crc16(kCheck, 9) == 0x29B1, "CRC-16/CCITT-FALSE check value");
  static_assert(wbc::drivers::crc32c(kCheck, 9) == 0xE3069283u, "CRC-32C check value");
  CHECK(wbc::drivers::crc16(kCheck, 0) == 0xFFFF);
  CHECK(wbc::drivers::crc32c(kCheck, 0) == 0u);
}

TEST_CASE("GIVEN random buffers WHEN hashed table-driven, bitwise and in two pieces THEN all agree") {
  std::mt19937 rng(7);
  std::uint8_t buf[80];
  for (int trial = 0; trial < 2000; ++trial) {
    const std::size_t n = rng() % sizeof(buf);
    for (std::size_t i = 0; i < n; ++i) buf[i] = static_cast<std::uint8_t>(rng());
    REQUIRE(wbc::drivers::crc16(buf, n) == crc16Bitwise(buf, n));
    REQUIRE(wbc::drivers::crc32c(buf, n) == crc32cBitwise(buf, n));
    const std::size_t cut = n == 0 ? 0 : rng() % n;
    REQUIRE(wbc::drivers::crc16Update(wbc::drivers::crc16Update(0xFFFF, buf, cut), buf + cut, n - cut) ==
            wbc::drivers::crc16(buf, n));
    REQUIRE(~wbc::drivers::crc32cUpdate(wbc::drivers::crc32cUpdate(0xFFFFFFFFu, buf, cut), buf + cut, n - cut) ==
            wbc::drivers::crc32c(buf, n));
  }
}

TEST_CASE("GIVEN a 16-byte state frame (data ID + 14 payload bytes) WHEN any 1 or 2 bits flip THEN CRC-16 detects it") {
  // CRC-16/CCITT has Hamming distance 4 at this length: every 1-, 2- and 3-bit error is detected.
  std::uint8_t msg[18] = {0x14, 0x12, 0x14, 0xC8, 0x29, 0x01, 0x29, 0x00, 0x87, 0xD6, 0x12, 0x00, 0x3C, 0xF6, 0xD7, 0x11};
  const std::uint16_t good = wbc::drivers::crc16(msg, 16);
  msg[16] = static_cast<std::uint8_t>(good & 0xFF);
  msg[17] = static_cast<std::uint8_t>(good >> 8);
  auto valid = [&] {
    const std::uint16_t c = wbc::drivers::crc16(msg, 16);
    return msg[16] == (c & 0xFF) && msg[17] == (c >> 8);
  };
  REQUIRE(valid());
  int undetected = 0;
  const int bits = 18 * 8;
  for (int a = 0; a < bits; ++a) {
    msg[a / 8] ^= static_cast<std::uint8_t>(1u << (a % 8));
    if (valid()) ++undetected;
    for (int b = a + 1; b < bits; ++b) {
      msg[b / 8] ^= static_cast<std::uint8_t>(1u << (b % 8));
      if (valid()) ++undetected;
      msg[b / 8] ^= static_cast<std::uint8_t>(1u << (b % 8));
    }
    msg[a / 8] ^= static_cast<std::uint8_t>(1u << (a % 8));
  }
  CHECK(undetected == 0);
  // 3-bit errors, sampled
  std::mt19937 rng(11);
  for (int t = 0; t < 200000; ++t) {
    int p[3];
    p[0] = static_cast<int>(rng() % bits);
    do p[1] = static_cast<int>(rng() % bits); while (p[1] == p[0]);
    do p[2] = static_cast<int>(rng() % bits); while (p[2] == p[0] || p[2] == p[1]);
    for (int k : p) msg[k / 8] ^= static_cast<std::uint8_t>(1u << (k % 8));
    if (valid()) ++undetected;
    for (int k : p) msg[k / 8] ^= static_cast<std::uint8_t>(1u << (k % 8));
  }
  CHECK(undetected == 0);
}

TEST_CASE("GIVEN a 48-byte command frame WHEN any 1 or 2 bits flip THEN CRC-32C detects it") {
  std::uint8_t msg[50];
  std::mt19937 rng(3);
  for (auto& b : msg) b = static_cast<std::uint8_t>(rng());
  const std::uint32_t good = wbc::drivers::crc32c(msg, 46);
  for (int i = 0; i < 4; ++i) msg[46 + i] = static_cast<std::uint8_t>(good >> (8 * i));
  auto valid = [&] {
    const std::uint32_t c = wbc::drivers::crc32c(msg, 46);
    for (int i = 0; i < 4; ++i)
      if (msg[46 + i] != static_cast<std::uint8_t>(c >> (8 * i))) return false;
    return true;
  };
  REQUIRE(valid());
  int undetected = 0;
  const int bits = 50 * 8;
  for (int a = 0; a < bits; ++a) {
    msg[a / 8] ^= static_cast<std::uint8_t>(1u << (a % 8));
    if (valid()) ++undetected;
    for (int b = a + 1; b < bits; ++b) {
      msg[b / 8] ^= static_cast<std::uint8_t>(1u << (b % 8));
      if (valid()) ++undetected;
      msg[b / 8] ^= static_cast<std::uint8_t>(1u << (b % 8));
    }
    msg[a / 8] ^= static_cast<std::uint8_t>(1u << (a % 8));
  }
  CHECK(undetected == 0);
}
