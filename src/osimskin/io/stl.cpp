// STL reader. Format reference: see stl.hpp (3D Systems StereoLithography Interface Spec.).
#include "osimskin/io/stl.hpp"

#include <array>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <unordered_map>
#include <vector>

#include "osimskin/core/error.hpp"
#include "osimskin/core/parse.hpp"

namespace osimskin::io {

namespace {

// Merges corners with identical coordinates into indexed vertices.
class Welder {
 public:
  int add(double x, double y, double z) {
    // -0.0 == 0.0, so hash the value, not the sign bit.
    const Key key{std::bit_cast<std::uint64_t>(x + 0.0), std::bit_cast<std::uint64_t>(y + 0.0),
                  std::bit_cast<std::uint64_t>(z + 0.0)};
    const auto [it, inserted] = index_.try_emplace(key, static_cast<int>(vertices_.size() / 3));
    if (inserted) vertices_.insert(vertices_.end(), {x, y, z});
    return it->second;
  }
  void reserve(std::size_t corners) { index_.reserve(corners / 4 + 16); }

  TriangleMesh finish(const std::vector<int>& triangles) const {
    TriangleMesh mesh;
    mesh.vertices = Eigen::Map<const MatrixX3dR>(vertices_.data(), static_cast<Eigen::Index>(vertices_.size() / 3), 3);
    mesh.triangles = Eigen::Map<const MatrixX3iR>(triangles.data(), static_cast<Eigen::Index>(triangles.size() / 3), 3);
    mesh.normals.resize(0, 3);
    return mesh;
  }

 private:
  using Key = std::array<std::uint64_t, 3>;
  struct Hash {
    std::size_t operator()(const Key& k) const noexcept {
      std::uint64_t h = 0x9E3779B97F4A7C15ull;
      for (auto v : k) h = (h ^ v) * 0xBF58476D1CE4E5B9ull, h ^= h >> 31;
      return static_cast<std::size_t>(h);
    }
  };
  std::unordered_map<Key, int, Hash> index_;
  std::vector<double> vertices_;
};

float load_float_le(const unsigned char* p) {
  const std::uint32_t bits = static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
                             (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
  return std::bit_cast<float>(bits);
}

TriangleMesh parse_binary(std::string_view bytes, const std::filesystem::path& name, std::uint64_t count) {
  const auto* data = reinterpret_cast<const unsigned char*>(bytes.data());
  Welder welder;
  welder.reserve(static_cast<std::size_t>(3 * count));
  std::vector<int> triangles;
  triangles.reserve(static_cast<std::size_t>(3 * count));
  for (std::uint64_t t = 0; t < count; ++t) {
    const unsigned char* record = data + 84 + 50 * t;
    for (int c = 0; c < 3; ++c) {
      const unsigned char* p = record + 12 + 12 * c;  // skip the facet normal
      const double x = load_float_le(p), y = load_float_le(p + 4), z = load_float_le(p + 8);
      if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) {
        throw_in_file(name, "binary STL triangle " + std::to_string(t) + " has a coordinate that is not finite");
      }
      triangles.push_back(welder.add(x, y, z));
    }
  }
  return welder.finish(triangles);
}

// Whitespace-separated words with the line they are on.
class Tokens {
 public:
  explicit Tokens(std::string_view text) : text_(text) {}

  // The next word, or empty at the end of the input.
  std::string_view next() {
    while (pos_ < text_.size() && is_space(text_[pos_])) {
      if (text_[pos_] == '\n') ++line_;
      ++pos_;
    }
    const std::size_t start = pos_;
    while (pos_ < text_.size() && !is_space(text_[pos_])) ++pos_;
    token_line_ = line_;
    return text_.substr(start, pos_ - start);
  }
  // Skips the rest of the current line (solid names may contain spaces).
  void skip_line() {
    while (pos_ < text_.size() && text_[pos_] != '\n') ++pos_;
  }
  std::size_t line() const { return token_line_; }

 private:
  static bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v'; }
  std::string_view text_;
  std::size_t pos_ = 0;
  std::size_t line_ = 1;
  std::size_t token_line_ = 1;
};

bool keyword_is(std::string_view token, std::string_view keyword) {
  if (token.size() != keyword.size()) return false;
  for (std::size_t i = 0; i < token.size(); ++i) {
    const char c = (token[i] >= 'A' && token[i] <= 'Z') ? static_cast<char>(token[i] - 'A' + 'a') : token[i];
    if (c != keyword[i]) return false;
  }
  return true;
}

std::string shown(std::string_view token) {
  if (token.empty()) return "the end of the file";
  std::string out(1, '"');  // built in steps: GCC 12 -O3 warns (-Wrestrict) on "\"" + string&&
  out.append(token.substr(0, 40));
  out += '"';
  return out;
}

TriangleMesh parse_ascii(std::string_view text, const std::filesystem::path& name) {
  Tokens in(text);
  Welder welder;
  std::vector<int> triangles;
  const auto expect = [&](std::string_view keyword, const char* context) {
    const auto t = in.next();
    if (!keyword_is(t, keyword)) {
      throw_at_line(name, in.line(), "expected \"" + std::string(keyword) + "\" " + context + ", got " + shown(t));
    }
  };
  const auto number = [&](const char* what) {
    const auto t = in.next();
    double v = 0.0;
    const auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    if (t.empty() || ec != std::errc() || ptr != t.data() + t.size()) {
      const auto parsed = parse_double(t);
      if (!parsed) throw_at_line(name, in.line(), std::string("expected a number (") + what + "), got " + shown(t));
      v = *parsed;
    }
    return v;
  };

  auto token = in.next();
  if (!keyword_is(token, "solid")) throw_at_line(name, in.line(), "expected \"solid\" at the start of an ASCII STL");
  in.skip_line();
  std::vector<int> loop;
  for (;;) {
    token = in.next();
    if (keyword_is(token, "endsolid")) {
      in.skip_line();
      token = in.next();
      if (token.empty()) break;
      if (!keyword_is(token, "solid"))
        throw_at_line(name, in.line(),
                      "expected \"solid\" or the end of the file after \"endsolid\", got " + shown(token));
      in.skip_line();
      continue;
    }
    if (!keyword_is(token, "facet")) {
      throw_at_line(name, in.line(), "expected \"facet\" or \"endsolid\", got " + shown(token));
    }
    expect("normal", "after \"facet\"");
    for (int i = 0; i < 3; ++i) number("facet normal component");
    expect("outer", "after the facet normal");
    expect("loop", "after \"outer\"");
    loop.clear();
    for (;;) {
      token = in.next();
      if (keyword_is(token, "endloop")) break;
      if (!keyword_is(token, "vertex"))
        throw_at_line(name, in.line(), "expected \"vertex\" or \"endloop\", got " + shown(token));
      const double x = number("vertex x"), y = number("vertex y"), z = number("vertex z");
      if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) {
        throw_at_line(name, in.line(), "vertex coordinate is not finite");
      }
      loop.push_back(welder.add(x, y, z));
    }
    if (loop.size() < 3)
      throw_at_line(name, in.line(), "a facet needs at least 3 vertices, got " + std::to_string(loop.size()));
    for (std::size_t k = 2; k < loop.size(); ++k) triangles.insert(triangles.end(), {loop[0], loop[k - 1], loop[k]});
    expect("endfacet", "after \"endloop\"");
  }
  return welder.finish(triangles);
}

}  // namespace

TriangleMesh parse_stl(std::string_view bytes, const std::filesystem::path& name) {
  if (bytes.size() >= 84) {
    const auto* p = reinterpret_cast<const unsigned char*>(bytes.data()) + 80;
    const std::uint64_t count = static_cast<std::uint64_t>(p[0]) | (static_cast<std::uint64_t>(p[1]) << 8) |
                                (static_cast<std::uint64_t>(p[2]) << 16) | (static_cast<std::uint64_t>(p[3]) << 24);
    if (84 + 50 * count == bytes.size()) return parse_binary(bytes, name, count);
  }
  // Not binary by size: it must be ASCII.
  const auto start = trim(bytes.substr(0, 256));
  if (start.size() < 5 || !keyword_is(start.substr(0, 5), "solid")) {
    if (bytes.size() >= 84) {
      throw_in_file(name, "not an STL file: neither binary (the size, " + std::to_string(bytes.size()) +
                              " bytes, is not 84 + 50 x the triangle count in bytes 80..83) nor ASCII (\"solid ...\")");
    }
    throw_in_file(name, "not an STL file: too short for binary STL (84 bytes at least) and not ASCII (\"solid ...\")");
  }
  return parse_ascii(bytes, name);
}

TriangleMesh read_stl(const std::filesystem::path& file) { return parse_stl(read_file_bytes(file), file); }

}  // namespace osimskin::io
