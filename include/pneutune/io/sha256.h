// SPDX-License-Identifier: MIT
#pragma once
// SHA-256 (FIPS 180-4) of files and strings, for provenance: fitted plant files, gains files and
// exported headers record the digest of every input they were made from.

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace pneutune {

/// Incremental SHA-256. Update() any number of times, then HexDigest() once.
class Sha256 {
 public:
  Sha256();
  void Update(const void* data, std::size_t size);
  void Update(std::string_view s) { Update(s.data(), s.size()); }
  /// Finishes the hash and returns the 32-byte digest as 64 lowercase hex characters.
  std::string HexDigest();

 private:
  void Block(const unsigned char* p);
  std::array<std::uint32_t, 8> h_;
  std::array<unsigned char, 64> buf_{};
  std::size_t buf_len_ = 0;
  std::uint64_t total_ = 0;  // bytes hashed
};

/// SHA-256 of a byte string, 64 lowercase hex characters.
std::string Sha256Hex(std::string_view data);

/// SHA-256 of a file's contents (read in chunks, any size). Throws InputError naming the file
/// if it cannot be opened or read.
std::string Sha256File(const std::string& path);

}  // namespace pneutune
