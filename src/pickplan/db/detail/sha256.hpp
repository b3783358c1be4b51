#pragma once
// SHA-256 (FIPS 180-4), streaming. Used for content hashes of meshes and hand files.
#include <array>
#include <cstdint>
#include <string>
#include <string_view>

namespace pickplan::db::detail {

class Sha256 {
 public:
  Sha256();
  void update(const void* data, std::size_t n);
  void update(std::string_view s) { update(s.data(), s.size()); }
  /// Finishes and returns the digest; the object must not be updated afterwards.
  std::array<std::uint8_t, 32> digest();
  std::string hex_digest();

 private:
  void block(const std::uint8_t* p);
  std::array<std::uint32_t, 8> h_;
  std::array<std::uint8_t, 64> buf_{};
  std::size_t buf_len_ = 0;
  std::uint64_t total_ = 0;
};

}  // namespace pickplan::db::detail
