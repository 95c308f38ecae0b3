// A glTF 2.0 document under construction: the JSON plus one binary buffer, written as a .glb
// (JSON chunk + BIN chunk) or a self-contained .gltf (the buffer as a base64 data URI).
//
// Written by hand on nlohmann::json rather than with tinygltf: tinygltf's writer has no notion
// of EXT_meshopt_compression (compressed bytes in one buffer, a data-less fallback buffer the
// views point into), would copy every buffer once more, and drags stb_image in; what the
// exporter needs is a few dozen lines of bookkeeping (4-byte alignment, view and accessor
// indices), kept here.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

namespace osimskin::gltf {

// glTF enums used by the exporter.
enum ComponentType : int {
  kByte = 5120,
  kUnsignedByte = 5121,
  kShort = 5122,
  kUnsignedShort = 5123,
  kUnsignedInt = 5125,
  kFloat = 5126,
};
enum ViewTarget : int { kNoTarget = 0, kArrayBuffer = 34962, kElementArrayBuffer = 34963 };

class Document {
 public:
  Document();

  nlohmann::json json;  // asset, scene(s), nodes, meshes, ...; "buffers" and "bufferViews" are managed here

  // Appends `bytes` (4-byte aligned) as a plain bufferView; `stride` 0 = tightly packed.
  int add_view(std::span<const std::byte> bytes, int target = kNoTarget, int stride = 0);

  // A bufferView whose data is stored compressed with EXT_meshopt_compression (mode ATTRIBUTES):
  // `count` elements of `stride` bytes (stride a multiple of 4, at most 256). The view itself
  // points into the fallback buffer (no data), as the extension prescribes.
  int add_meshopt_attribute_view(const void* data, std::size_t count, std::size_t stride, int target = kNoTarget);
  // Triangle-list indices, compressed with EXT_meshopt_compression mode TRIANGLES; the decoded
  // view holds 16-bit indices when `index_bytes` is 2, else 32-bit.
  int add_meshopt_triangle_view(std::span<const std::uint32_t> indices, std::size_t vertex_count, int index_bytes);

  // Appends an accessor; returns its index. `view` < 0: no bufferView (all zeros, or sparse).
  int add_accessor(int view, int component_type, std::size_t count, std::string_view type, bool normalized = false,
                   const nlohmann::json& min = nullptr, const nlohmann::json& max = nullptr,
                   std::size_t byte_offset = 0);

  // Convenience: a tightly packed view plus accessor for plain arrays.
  int add_floats(std::span<const float> values, std::string_view type, int target = kNoTarget,
                 bool with_min_max = false);

  // Adds the name to extensionsUsed (and extensionsRequired when `required`), once.
  void use_extension(const std::string& name, bool required);

  // Bytes of the binary buffer so far (compressed data included).
  std::size_t binary_size() const { return bin_.size(); }

  // The document as a binary glTF (.glb) and as a self-contained .gltf (JSON text).
  std::string glb() const;
  std::string gltf_embedded() const;

 private:
  nlohmann::json finished_json(bool embed_base64) const;
  std::size_t append(const void* data, std::size_t size);

  std::string bin_;
  std::size_t fallback_size_ = 0;  // bytes the meshopt fallback buffer stands for
};

// Standard base64 (RFC 4648, with padding).
std::string base64(std::string_view bytes);

template <typename T>
std::span<const std::byte> bytes_of(std::span<const T> values) {
  return std::as_bytes(values);
}

}  // namespace osimskin::gltf
