#pragma once
// Reading fuzzer input bytes as frames. A frame record is: flags byte, id (2 bytes, 11 bits),
// length byte (mod 65), then the payload (zero-padded when the input runs out).
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "wbc/drivers/can_frame.hpp"

namespace wbc::fuzz {

class Input {
 public:
  Input(const std::uint8_t* data, std::size_t size) : p_(data), end_(data + size) {}
  bool empty() const { return p_ >= end_; }
  std::uint8_t byte() { return p_ < end_ ? *p_++ : 0; }
  void bytes(std::uint8_t* out, std::size_t n) {
    const std::size_t have = static_cast<std::size_t>(end_ - p_) < n ? static_cast<std::size_t>(end_ - p_) : n;
    if (have > 0) std::memcpy(out, p_, have);
    if (have < n) std::memset(out + have, 0, n - have);
    p_ += have;
  }
  drivers::CanFrame frame() {
    drivers::CanFrame f;
    const std::uint8_t flags = byte();
    f.flags = static_cast<std::uint8_t>(flags & 0x1F);
    f.id = static_cast<std::uint32_t>(byte()) | (static_cast<std::uint32_t>(byte() & 0x07) << 8);
    f.len = static_cast<std::uint8_t>(byte() % 65);
    bytes(f.data, f.len);
    return f;
  }

 private:
  const std::uint8_t* p_;
  const std::uint8_t* end_;
};

}  // namespace wbc::fuzz
