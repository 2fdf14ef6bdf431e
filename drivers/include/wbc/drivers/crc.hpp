#pragma once
/// The two end-to-end CRCs of the joint protocol (docs/can-protocol.md), table-driven, with the
/// tables built at compile time. Pure functions; no allocation.
///   CRC-16/CCITT-FALSE: poly 0x1021, init 0xFFFF, not reflected, xorout 0; check("123456789") = 0x29B1
///   CRC-32C (Castagnoli): poly 0x1EDC6F41 (reflected 0x82F63B78), init and xorout 0xFFFFFFFF;
///                         check("123456789") = 0xE3069283
/// Both are computed in two steps so the data ID (which is not transmitted) can go first.
#include <array>
#include <cstddef>
#include <cstdint>

namespace wbc::drivers {

namespace detail {
constexpr std::array<std::uint16_t, 256> makeCrc16Table() {
  std::array<std::uint16_t, 256> t{};
  for (unsigned i = 0; i < 256; ++i) {
    unsigned c = i << 8;
    for (int b = 0; b < 8; ++b) c = (c & 0x8000u) != 0 ? (c << 1) ^ 0x1021u : c << 1;
    t[i] = static_cast<std::uint16_t>(c & 0xFFFFu);
  }
  return t;
}
constexpr std::array<std::uint32_t, 256> makeCrc32cTable() {
  std::array<std::uint32_t, 256> t{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int b = 0; b < 8; ++b) c = (c & 1u) != 0 ? (c >> 1) ^ 0x82F63B78u : c >> 1;
    t[i] = c;
  }
  return t;
}
inline constexpr std::array<std::uint16_t, 256> kCrc16Table = makeCrc16Table();
inline constexpr std::array<std::uint32_t, 256> kCrc32cTable = makeCrc32cTable();
}  // namespace detail

/// Feeds n bytes into a running CRC-16/CCITT-FALSE register (start with 0xFFFF).
constexpr std::uint16_t crc16Update(std::uint16_t crc, const std::uint8_t* data, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    const auto index = static_cast<std::uint8_t>((crc >> 8) ^ data[i]);
    crc = static_cast<std::uint16_t>((crc << 8) ^ detail::kCrc16Table[index]);
  }
  return crc;
}
constexpr std::uint16_t crc16(const std::uint8_t* data, std::size_t n) { return crc16Update(0xFFFFu, data, n); }

/// Feeds n bytes into a running CRC-32C register (start with 0xFFFFFFFF, finish with ~).
constexpr std::uint32_t crc32cUpdate(std::uint32_t reg, const std::uint8_t* data, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) reg = (reg >> 8) ^ detail::kCrc32cTable[(reg ^ data[i]) & 0xFFu];
  return reg;
}
constexpr std::uint32_t crc32c(const std::uint8_t* data, std::size_t n) {
  return ~crc32cUpdate(0xFFFFFFFFu, data, n);
}

}  // namespace wbc::drivers
