// content_hash and ContentHasher over libxxhash's XXH64.
#include "osimskin/core/content_hash.hpp"

#include <new>

#include <xxhash.h>

namespace osimskin {

std::uint64_t content_hash(std::span<const std::byte> bytes, std::uint64_t seed) {
  return XXH64(bytes.data(), bytes.size(), seed);
}

std::uint64_t content_hash(std::string_view text, std::uint64_t seed) { return XXH64(text.data(), text.size(), seed); }

void ContentHasher::FreeState::operator()(XXH64_state_s* state) const { XXH64_freeState(state); }

ContentHasher::ContentHasher(std::uint64_t seed) : state_(XXH64_createState()) {
  if (!state_) throw std::bad_alloc();
  XXH64_reset(state_.get(), seed);
}

ContentHasher& ContentHasher::add(std::span<const std::byte> bytes) {
  XXH64_update(state_.get(), bytes.data(), bytes.size());
  return *this;
}

ContentHasher& ContentHasher::add(std::string_view text) {
  XXH64_update(state_.get(), text.data(), text.size());
  return *this;
}

std::uint64_t ContentHasher::digest() const { return XXH64_digest(state_.get()); }

}  // namespace osimskin
