// A stable 64-bit hash of bytes, for cache file names, cache keys and checksums that must agree
// across builds, runs and machines (std::hash promises none of that): XXH64 (xxHash, Yann
// Collet), computed by libxxhash. Not for security.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string_view>

struct XXH64_state_s;  // libxxhash's streaming state, kept out of this header

namespace osimskin {

// XXH64 of `bytes` with `seed` (XXH64 of no bytes with seed 0 is 0xEF46DB3751D8E999).
std::uint64_t content_hash(std::span<const std::byte> bytes, std::uint64_t seed = 0);
// The same over the bytes of `text`.
std::uint64_t content_hash(std::string_view text, std::uint64_t seed = 0);

// XXH64 of bytes given in pieces: digest() equals content_hash of everything added so far, in
// order, however it was cut into pieces; adding may go on after a digest.
class ContentHasher {
 public:
  explicit ContentHasher(std::uint64_t seed = 0);
  ContentHasher& add(std::span<const std::byte> bytes);
  ContentHasher& add(std::string_view text);
  std::uint64_t digest() const;

 private:
  struct FreeState {
    void operator()(XXH64_state_s* state) const;
  };
  std::unique_ptr<XXH64_state_s, FreeState> state_;
};

}  // namespace osimskin
