#include "osimskin/export/gltf_document.hpp"

#include <cstring>
#include <stdexcept>
#include <vector>

#include <meshoptimizer.h>

namespace osimskin::gltf {

namespace {
constexpr std::size_t pad4(std::size_t n) { return (n + 3) & ~std::size_t{3}; }

void put_u32(std::string& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xffu));
}
}  // namespace

Document::Document() {
  json = {{"asset", {{"version", "2.0"}}},        {"scenes", nlohmann::json::array()},
          {"nodes", nlohmann::json::array()},     {"meshes", nlohmann::json::array()},
          {"accessors", nlohmann::json::array()}, {"bufferViews", nlohmann::json::array()}};
}

std::size_t Document::append(const void* data, std::size_t size) {
  const std::size_t offset = bin_.size();
  bin_.append(static_cast<const char*>(data), size);
  bin_.resize(pad4(bin_.size()), '\0');
  return offset;
}

int Document::add_view(std::span<const std::byte> bytes, int target, int stride) {
  const std::size_t offset = append(bytes.data(), bytes.size());
  nlohmann::json v{{"buffer", 0}, {"byteOffset", offset}, {"byteLength", bytes.size()}};
  if (stride > 0) v["byteStride"] = stride;
  if (target != kNoTarget) v["target"] = target;
  json["bufferViews"].push_back(std::move(v));
  return static_cast<int>(json["bufferViews"].size()) - 1;
}

int Document::add_meshopt_attribute_view(const void* data, std::size_t count, std::size_t stride, int target) {
  if (stride % 4 != 0 || stride == 0 || stride > 256)
    throw std::invalid_argument("meshopt attribute stride must be 4..256, a multiple of 4");
  std::vector<unsigned char> encoded(meshopt_encodeVertexBufferBound(count, stride));
  encoded.resize(meshopt_encodeVertexBuffer(encoded.data(), encoded.size(), data, count, stride));
  const std::size_t offset = append(encoded.data(), encoded.size());
  const std::size_t fallback_offset = fallback_size_;
  fallback_size_ = pad4(fallback_size_ + count * stride);
  nlohmann::json v{{"buffer", 1},
                   {"byteOffset", fallback_offset},
                   {"byteLength", count * stride},
                   {"extensions",
                    {{"EXT_meshopt_compression",
                      {{"buffer", 0},
                       {"byteOffset", offset},
                       {"byteLength", encoded.size()},
                       {"byteStride", stride},
                       {"mode", "ATTRIBUTES"},
                       {"count", count}}}}}};
  // Vertex attributes need the stride on the view itself too (the decoded layout).
  if (target == kArrayBuffer) v["byteStride"] = stride;
  if (target != kNoTarget) v["target"] = target;
  json["bufferViews"].push_back(std::move(v));
  use_extension("EXT_meshopt_compression", true);
  return static_cast<int>(json["bufferViews"].size()) - 1;
}

int Document::add_meshopt_triangle_view(std::span<const std::uint32_t> indices, std::size_t vertex_count,
                                        int index_bytes) {
  if (indices.size() % 3 != 0) throw std::invalid_argument("triangle indices must come in threes");
  std::vector<unsigned char> encoded(meshopt_encodeIndexBufferBound(indices.size(), vertex_count));
  encoded.resize(meshopt_encodeIndexBuffer(encoded.data(), encoded.size(), indices.data(), indices.size()));
  const std::size_t offset = append(encoded.data(), encoded.size());
  const std::size_t stride = index_bytes == 2 ? 2 : 4;
  const std::size_t fallback_offset = fallback_size_;
  fallback_size_ = pad4(fallback_size_ + indices.size() * stride);
  json["bufferViews"].push_back({{"buffer", 1},
                                 {"byteOffset", fallback_offset},
                                 {"byteLength", indices.size() * stride},
                                 {"target", kElementArrayBuffer},
                                 {"extensions",
                                  {{"EXT_meshopt_compression",
                                    {{"buffer", 0},
                                     {"byteOffset", offset},
                                     {"byteLength", encoded.size()},
                                     {"byteStride", stride},
                                     {"mode", "TRIANGLES"},
                                     {"count", indices.size()}}}}}});
  use_extension("EXT_meshopt_compression", true);
  return static_cast<int>(json["bufferViews"].size()) - 1;
}

int Document::add_accessor(int view, int component_type, std::size_t count, std::string_view type, bool normalized,
                           const nlohmann::json& min, const nlohmann::json& max, std::size_t byte_offset) {
  nlohmann::json a{{"componentType", component_type}, {"count", count}, {"type", std::string(type)}};
  if (view >= 0) {
    a["bufferView"] = view;
    if (byte_offset > 0) a["byteOffset"] = byte_offset;
  }
  if (normalized) a["normalized"] = true;
  if (!min.is_null()) a["min"] = min;
  if (!max.is_null()) a["max"] = max;
  json["accessors"].push_back(std::move(a));
  return static_cast<int>(json["accessors"].size()) - 1;
}

int Document::add_floats(std::span<const float> values, std::string_view type, int target, bool with_min_max) {
  const std::size_t n = type == "SCALAR" ? 1
                        : type == "VEC2" ? 2
                        : type == "VEC3" ? 3
                        : type == "VEC4" ? 4
                        : type == "MAT4" ? 16
                                         : 0;
  if (n == 0 || values.size() % n != 0) throw std::invalid_argument("add_floats: values do not fill whole elements");
  nlohmann::json mn = nullptr, mx = nullptr;
  if (with_min_max && !values.empty()) {
    std::vector<float> lo(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(n)), hi = lo;
    for (std::size_t i = 0; i < values.size(); ++i) {
      lo[i % n] = std::min(lo[i % n], values[i]);
      hi[i % n] = std::max(hi[i % n], values[i]);
    }
    mn = lo;
    mx = hi;
  }
  const int view = add_view(bytes_of(values), target);
  return add_accessor(view, kFloat, values.size() / n, type, false, mn, mx);
}

void Document::use_extension(const std::string& name, bool required) {
  auto add = [&](const char* key) {
    auto& list = json[key];
    if (!list.is_array()) list = nlohmann::json::array();
    for (const auto& e : list) {
      if (e == name) return;
    }
    list.push_back(name);
  };
  add("extensionsUsed");
  if (required) add("extensionsRequired");
}

nlohmann::json Document::finished_json(bool embed_base64) const {
  nlohmann::json j = json;
  nlohmann::json buffer{{"byteLength", bin_.size()}};
  if (embed_base64) buffer["uri"] = "data:application/octet-stream;base64," + base64(bin_);
  j["buffers"] = nlohmann::json::array({buffer});
  if (fallback_size_ > 0) {
    j["buffers"].push_back(
        {{"byteLength", fallback_size_}, {"extensions", {{"EXT_meshopt_compression", {{"fallback", true}}}}}});
  }
  // The validator flags empty top-level arrays.
  for (auto it = j.begin(); it != j.end();) {
    if (it->is_array() && it->empty()) {
      it = j.erase(it);
    } else {
      ++it;
    }
  }
  return j;
}

std::string Document::glb() const {
  std::string text = finished_json(false).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  text.resize(pad4(text.size()), ' ');  // the JSON chunk is padded with spaces
  const std::size_t total = 12 + 8 + text.size() + 8 + bin_.size();
  std::string out;
  out.reserve(total);
  put_u32(out, 0x46546C67u);  // "glTF"
  put_u32(out, 2);
  put_u32(out, static_cast<std::uint32_t>(total));
  put_u32(out, static_cast<std::uint32_t>(text.size()));
  put_u32(out, 0x4E4F534Au);  // "JSON"
  out += text;
  put_u32(out, static_cast<std::uint32_t>(bin_.size()));  // bin_ is kept 4-aligned
  put_u32(out, 0x004E4942u);                              // "BIN\0"
  out += bin_;
  return out;
}

std::string Document::gltf_embedded() const {
  return finished_json(true).dump(1, ' ', false, nlohmann::json::error_handler_t::replace);
}

std::string base64(std::string_view bytes) {
  static constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const std::uint32_t v = (std::uint32_t(static_cast<unsigned char>(bytes[i])) << 16) |
                            (std::uint32_t(static_cast<unsigned char>(bytes[i + 1])) << 8) |
                            static_cast<unsigned char>(bytes[i + 2]);
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += kAlphabet[(v >> 6) & 63];
    out += kAlphabet[v & 63];
  }
  if (i < bytes.size()) {
    std::uint32_t v = std::uint32_t(static_cast<unsigned char>(bytes[i])) << 16;
    if (i + 1 < bytes.size()) v |= std::uint32_t(static_cast<unsigned char>(bytes[i + 1])) << 8;
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += i + 1 < bytes.size() ? kAlphabet[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

}  // namespace osimskin::gltf
