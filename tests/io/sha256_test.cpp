// SPDX-License-Identifier: MIT
#include "pneutune/io/sha256.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "pneutune/io/error.h"

namespace pneutune {
namespace {

// FIPS 180-4 / NIST CSRC example vectors.
TEST(Sha256, KnownVectors) {
  EXPECT_EQ(Sha256Hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(Sha256Hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  // 56 bytes: the padding no longer fits in the first block.
  EXPECT_EQ(Sha256Hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  // One million 'a' (NIST long message).
  EXPECT_EQ(Sha256Hex(std::string(1000000, 'a')),
            "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

TEST(Sha256, IncrementalEqualsOneShot) {
  // Feeding in pieces that straddle the 64-byte block boundary in every way gives the same digest.
  std::string msg;
  for (int i = 0; i < 300; ++i) msg += static_cast<char>(i * 7 + 3);
  const std::string expected = Sha256Hex(msg);
  for (std::size_t piece = 1; piece <= 130; ++piece) {
    Sha256 s;
    for (std::size_t at = 0; at < msg.size(); at += piece) s.Update(std::string_view(msg).substr(at, piece));
    EXPECT_EQ(s.HexDigest(), expected) << "piece " << piece;
  }
}

TEST(Sha256, FileEqualsString) {
  const std::string path =
      (std::filesystem::path(::testing::TempDir()) / ("sha256_test_" + std::to_string(::getpid()) + ".bin"))
          .string();
  // Larger than the 1 MiB read chunk, with NUL bytes: the file is hashed as bytes.
  std::string content(3 * (1 << 20) + 17, '\0');
  for (std::size_t i = 0; i < content.size(); ++i) content[i] = static_cast<char>((i * 2654435761u) >> 13);
  std::ofstream(path, std::ios::binary) << content;
  EXPECT_EQ(Sha256File(path), Sha256Hex(content));
  std::filesystem::remove(path);
  EXPECT_THROW(Sha256File(path), InputError);
  EXPECT_THROW(Sha256File(::testing::TempDir()), InputError);
}

}  // namespace
}  // namespace pneutune
