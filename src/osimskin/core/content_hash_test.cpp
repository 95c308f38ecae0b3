// content_hash is XXH64: the reference vectors published with xxHash and its ports (the empty
// input, short and long inputs across the 32-byte stripe, seeds), and the streaming form agrees
// with the one-shot form however the input is cut.
#include "osimskin/core/content_hash.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace osimskin {
namespace {

struct Vector {
  const char* text;
  std::uint64_t seed;
  std::uint64_t xxh64;
};

constexpr Vector kVectors[] = {
    {"", 0, 0xEF46DB3751D8E999ULL},
    {"", 1, 0xD5AFBA1336A3BE4BULL},
    {"a", 0, 0xD24EC4F1A98C6E5BULL},
    {"abc", 0, 0x44BC2CF5AD770999ULL},
    {"message digest", 0, 0x066ED728FCEEB3BEULL},
    {"abcdefghijklmnopqrstuvwxyz", 0, 0xCFE1F278FA89835CULL},
    {"Call me Ishmael. Some years ago--never mind how long precisely-", 0, 0x02A2E85470D6FD96ULL},
    {"12345678901234567890123456789012345678901234567890123456789012345678901234567890", 0, 0xE04A477F19EE145DULL},
};

TEST(ContentHash, IsXxh64) {
  for (const auto& v : kVectors) {
    const std::string_view text(v.text);
    EXPECT_EQ(content_hash(text, v.seed), v.xxh64) << '"' << text << "\" seed " << v.seed;
    EXPECT_EQ(content_hash(std::as_bytes(std::span(text.data(), text.size())), v.seed), v.xxh64) << '"' << text << '"';
  }
}

TEST(ContentHash, StreamingEqualsOneShotWhateverTheCuts) {
  std::string bytes(1000, '\0');
  for (std::size_t i = 0; i < bytes.size(); ++i) bytes[i] = static_cast<char>(i * 131 + 7);
  for (std::uint64_t seed : {0ULL, 2ULL}) {
    const std::uint64_t whole = content_hash(bytes, seed);
    for (std::size_t piece : {1u, 3u, 31u, 32u, 33u, 999u}) {
      ContentHasher h(seed);
      for (std::size_t i = 0; i < bytes.size(); i += piece) h.add(std::string_view(bytes).substr(i, piece));
      EXPECT_EQ(h.digest(), whole) << "pieces of " << piece;
    }
  }
  ContentHasher h;
  EXPECT_EQ(h.digest(), 0xEF46DB3751D8E999ULL);
  h.add("ab");
  EXPECT_EQ(h.digest(), content_hash("ab"));  // a digest does not end the stream
  h.add(std::as_bytes(std::span("c", 1)));
  EXPECT_EQ(h.digest(), 0x44BC2CF5AD770999ULL);
}

}  // namespace
}  // namespace osimskin
