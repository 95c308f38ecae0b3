// VTK XML PolyData reader. Format reference: see vtp.hpp ("VTK File Formats", XML section).
#include "osimskin/io/vtp.hpp"

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <zlib.h>

#include "osimskin/core/error.hpp"
#include "osimskin/core/parse.hpp"
#include "osimskin/io/xml.hpp"

namespace osimskin::io {

namespace {

// ---------------------------------------------------------------------------------------------
// Scalar types of DataArray's type= attribute.

enum class Kind { Signed, Unsigned, Float };

struct Scalar {
  std::string_view name;
  std::size_t size;
  Kind kind;
};

constexpr Scalar kScalars[] = {
    {"Int8", 1, Kind::Signed},     {"UInt8", 1, Kind::Unsigned},  {"Int16", 2, Kind::Signed},
    {"UInt16", 2, Kind::Unsigned}, {"Int32", 4, Kind::Signed},    {"UInt32", 4, Kind::Unsigned},
    {"Int64", 8, Kind::Signed},    {"UInt64", 8, Kind::Unsigned}, {"Float32", 4, Kind::Float},
    {"Float64", 8, Kind::Float},
};

// zlib's deflate cannot compress better than about 1032:1, so a block header that claims more
// is lying; the bound keeps a forged header from making us allocate gigabytes.
constexpr std::uint64_t kMaxInflateRatio = 1032;
// The most a mesh's binary arrays may decode to: 256 MiB, 40 times the largest shared bone mesh.
constexpr std::uint64_t kMaxDecodedBytes = std::uint64_t{256} << 20;

struct Context {
  explicit Context(const xml::Document& d) : doc(d) {}
  const xml::Document& doc;
  bool big_endian = false;
  std::size_t header_size = 4;  // bytes of one header integer (UInt32 or UInt64)
  std::string compressor;       // "" or the compressor= attribute
  bool has_appended = false;
  bool appended_base64 = false;
  pugi::xml_node appended_node;
  std::string_view appended;  // bytes after the '_' marker
  // Binary bytes all arrays together may still decode to. Every array's data is stored once
  // in a file, so the total cannot exceed the input times zlib's ratio; arrays pointing at
  // the same appended bytes cannot multiply a small file into gigabytes.
  std::uint64_t budget = 0;
};

[[noreturn]] void fail(const Context& ctx, pugi::xml_node node, const std::string& message) {
  xml::fail(ctx.doc, node, message);
}

void spend(Context& ctx, pugi::xml_node node, std::uint64_t bytes) {
  if (bytes > ctx.budget) {
    fail(ctx, node,
         "the binary arrays decode to more bytes than a file of this size can hold (" + std::to_string(bytes) +
             " more, " + std::to_string(ctx.budget) + " left)");
  }
  ctx.budget -= bytes;
}

// ---------------------------------------------------------------------------------------------
// Byte sources for binary data: raw bytes, or base64 text decoded on the fly.

class RawReader {
 public:
  explicit RawReader(std::string_view data) : data_(data) {}
  std::size_t max_remaining() const { return data_.size() - pos_; }
  bool read(std::size_t n, unsigned char* out) {
    if (n > max_remaining()) {
      error_ = "the data ends early";
      return false;
    }
    if (n) std::memcpy(out, data_.data() + pos_, n);
    pos_ += n;
    return true;
  }
  const char* error() const { return error_; }

 private:
  std::string_view data_;
  std::size_t pos_ = 0;
  const char* error_ = "";
};

// Decodes base64 (RFC 4648) as a sequence of padded runs: VTK encodes a compressed array's
// header and its data as two separate runs, so '=' may end any group, not only the last one.
// Whitespace between characters is skipped.
class Base64Reader {
 public:
  explicit Base64Reader(std::string_view text) : text_(text) {}

  // At most this many bytes can still come out (3 per 4 characters, plus any buffered).
  std::size_t max_remaining() const { return (pending_end_ - pending_pos_) + (text_.size() - pos_) / 4 * 3 + 3; }

  bool read(std::size_t n, unsigned char* out) {
    while (n > 0) {
      if (pending_pos_ == pending_end_ && !next_group()) return false;
      const std::size_t k = std::min<std::size_t>(n, pending_end_ - pending_pos_);
      std::memcpy(out, pending_ + pending_pos_, k);
      pending_pos_ += k;
      out += k;
      n -= k;
    }
    return true;
  }
  const char* error() const { return error_; }

 private:
  static int value_of(unsigned char c) {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+') return 62;
    if (c == '/') return 63;
    if (c == '=') return -2;
    if (c == ' ' || c == '\t' || c == '\r' || c == '\n') return -3;
    return -1;
  }

  bool next_group() {
    int v[4];
    int count = 0;
    int pads = 0;
    while (count < 4 && pos_ < text_.size()) {
      const int x = value_of(static_cast<unsigned char>(text_[pos_++]));
      if (x == -3) continue;
      if (x == -1) {
        error_ = "a character that is not base64";
        return false;
      }
      if (x == -2) {
        // '=' only in the last two places of a group, and nothing but '=' after it in the group.
        if (count < 2) {
          error_ = "misplaced '=' padding";
          return false;
        }
        ++pads;
        v[count++] = 0;
        continue;
      }
      if (pads) {
        error_ = "misplaced '=' padding";
        return false;
      }
      v[count++] = x;
    }
    if (count == 0) {
      error_ = "the base64 data ends early";
      return false;
    }
    if (count < 4) {
      // An unpadded tail of 2 or 3 characters is tolerated; 1 character holds no whole byte.
      if (count == 1) {
        error_ = "the base64 data ends early";
        return false;
      }
      pads = 4 - count;
      for (int i = count; i < 4; ++i) v[i] = 0;
    }
    const std::uint32_t bits = (static_cast<std::uint32_t>(v[0]) << 18) | (static_cast<std::uint32_t>(v[1]) << 12) |
                               (static_cast<std::uint32_t>(v[2]) << 6) | static_cast<std::uint32_t>(v[3]);
    pending_[0] = static_cast<unsigned char>(bits >> 16);
    pending_[1] = static_cast<unsigned char>(bits >> 8);
    pending_[2] = static_cast<unsigned char>(bits);
    pending_pos_ = 0;
    pending_end_ = static_cast<std::size_t>(3 - pads);
    return true;
  }

  std::string_view text_;
  std::size_t pos_ = 0;
  unsigned char pending_[3] = {0, 0, 0};
  std::size_t pending_pos_ = 0;
  std::size_t pending_end_ = 0;
  const char* error_ = "";
};

// ---------------------------------------------------------------------------------------------
// Binary payloads: header + (possibly compressed) bytes.

std::uint64_t load_uint(const unsigned char* p, std::size_t size, bool big_endian) {
  std::uint64_t v = 0;
  for (std::size_t i = 0; i < size; ++i) {
    const std::size_t shift = 8 * (big_endian ? size - 1 - i : i);
    v |= static_cast<std::uint64_t>(p[i]) << shift;
  }
  return v;
}

template <class Reader>
std::uint64_t read_header_uint(Reader& in, const Context& ctx, pugi::xml_node node, const char* what) {
  unsigned char buf[8];
  if (!in.read(ctx.header_size, buf)) {
    fail(ctx, node, std::string("binary data truncated in the ") + what + " (" + in.error() + ")");
  }
  return load_uint(buf, ctx.header_size, ctx.big_endian);
}

void inflate_block(const Context& ctx, pugi::xml_node node, const unsigned char* in, std::size_t in_size,
                   std::size_t out_size, std::vector<unsigned char>& out, std::size_t block) {
  if (in_size > std::numeric_limits<uInt>::max() || out_size >= std::numeric_limits<uInt>::max()) {
    fail(ctx, node, "compressed block " + std::to_string(block) + " is too large for zlib");
  }
  z_stream zs{};
  if (inflateInit(&zs) != Z_OK) fail(ctx, node, "cannot initialise zlib");
  struct Guard {
    z_stream* z;
    ~Guard() { inflateEnd(z); }
  } guard{&zs};
  zs.next_in = const_cast<Bytef*>(in);  // zlib's API is not const-correct; it does not write
  zs.avail_in = static_cast<uInt>(in_size);

  // Grow the output as inflate actually produces bytes (one spare byte detects overlong
  // streams), so the allocation follows the data, not the header's claim.
  const std::size_t base = out.size();
  std::size_t capacity = std::min<std::size_t>(out_size + 1, std::max<std::size_t>(4 * in_size, 65536));
  std::size_t produced = 0;
  for (;;) {
    out.resize(base + capacity);
    zs.next_out = out.data() + base + produced;
    zs.avail_out = static_cast<uInt>(capacity - produced);
    const int ret = inflate(&zs, Z_NO_FLUSH);
    produced = capacity - zs.avail_out;
    if (ret == Z_STREAM_END) break;
    if (ret == Z_OK || ret == Z_BUF_ERROR) {
      if (zs.avail_out == 0 && capacity < out_size + 1) {
        capacity = std::min<std::size_t>(out_size + 1, 2 * capacity);
        continue;
      }
      if (zs.avail_out == 0) break;  // more output than declared: reported below
      fail(ctx, node, "compressed block " + std::to_string(block) + " is truncated (the zlib stream does not end)");
    }
    fail(ctx, node,
         "compressed block " + std::to_string(block) + " is not valid zlib data" +
             (zs.msg ? std::string(" (") + zs.msg + ")" : std::string()));
  }
  if (produced != out_size) {
    fail(ctx, node,
         "compressed block " + std::to_string(block) + " inflates to " +
             (produced > out_size ? "more than " + std::to_string(out_size) : std::to_string(produced)) +
             " bytes, but the header says " + std::to_string(out_size));
  }
  out.resize(base + produced);
}

template <class Reader>
std::vector<unsigned char> read_payload(Reader& in, Context& ctx, pugi::xml_node node) {
  std::vector<unsigned char> bytes;
  if (ctx.compressor.empty()) {
    const std::uint64_t n = read_header_uint(in, ctx, node, "header");
    if (n > in.max_remaining()) {
      fail(ctx, node,
           "the header claims " + std::to_string(n) + " bytes of data, but at most " +
               std::to_string(in.max_remaining()) + " remain");
    }
    spend(ctx, node, n);
    bytes.resize(static_cast<std::size_t>(n));
    if (!in.read(bytes.size(), bytes.data()))
      fail(ctx, node, std::string("binary data truncated (") + in.error() + ")");
    return bytes;
  }
  if (ctx.compressor != "vtkZLibDataCompressor") {
    fail(ctx, node, "compressor \"" + ctx.compressor + "\" is not supported (only vtkZLibDataCompressor)");
  }
  const std::uint64_t nblocks = read_header_uint(in, ctx, node, "compression header");
  const std::uint64_t block_size = read_header_uint(in, ctx, node, "compression header");
  const std::uint64_t last_size = read_header_uint(in, ctx, node, "compression header");
  if (nblocks > in.max_remaining() / ctx.header_size) {
    fail(ctx, node,
         "the compression header claims " + std::to_string(nblocks) + " blocks, more than the data can hold");
  }
  if (nblocks > 0 && block_size == 0) fail(ctx, node, "the compression header gives a block size of 0");
  if (last_size > block_size) {
    fail(ctx, node,
         "the compression header's last block size (" + std::to_string(last_size) + ") exceeds its block size (" +
             std::to_string(block_size) + ")");
  }
  std::vector<std::uint64_t> compressed(static_cast<std::size_t>(nblocks));
  std::uint64_t total_in = 0, total_out = 0;
  for (std::size_t b = 0; b < compressed.size(); ++b) {
    compressed[b] = read_header_uint(in, ctx, node, "compression header");
    const std::uint64_t out_size = (b + 1 == compressed.size() && last_size != 0) ? last_size : block_size;
    if (compressed[b] > in.max_remaining() || (total_in += compressed[b]) > in.max_remaining()) {
      fail(ctx, node, "the compression header claims more compressed bytes than the data holds");
    }
    if (out_size > (compressed[b] + 1) * kMaxInflateRatio) {
      fail(ctx, node,
           "the compression header claims block " + std::to_string(b) + " inflates " + std::to_string(compressed[b]) +
               " bytes to " + std::to_string(out_size) + ", more than zlib can");
    }
    total_out += out_size;
  }
  spend(ctx, node, total_out);
  bytes.reserve(std::min<std::uint64_t>(total_out, 4 * total_in + 65536));
  std::vector<unsigned char> block;
  for (std::size_t b = 0; b < compressed.size(); ++b) {
    const std::uint64_t out_size = (b + 1 == compressed.size() && last_size != 0) ? last_size : block_size;
    block.resize(static_cast<std::size_t>(compressed[b]));
    if (!in.read(block.size(), block.data())) {
      fail(ctx, node, "compressed block " + std::to_string(b) + " is truncated (" + in.error() + ")");
    }
    inflate_block(ctx, node, block.data(), block.size(), static_cast<std::size_t>(out_size), bytes, b);
  }
  return bytes;
}

// ---------------------------------------------------------------------------------------------
// DataArray values.

const Scalar& scalar_of(const Context& ctx, pugi::xml_node array) {
  const std::string_view type = array.attribute("type").value();
  for (const auto& s : kScalars) {
    if (s.name == type) return s;
  }
  fail(ctx, array,
       "unsupported DataArray type \"" + std::string(type) +
           "\": expected Int8, UInt8, Int16, UInt16, Int32, UInt32, Int64, UInt64, Float32 or Float64");
}

// One element of a binary array, as double or as int64 (with a range flag for UInt64).
struct Element {
  double real;
  std::int64_t integer;
  bool integer_ok;  // false for floats and for UInt64 values above INT64_MAX
};

Element element_at(const unsigned char* p, const Scalar& s, bool big_endian) {
  const std::uint64_t bits = load_uint(p, s.size, big_endian);
  Element e{0.0, 0, true};
  if (s.kind == Kind::Float) {
    if (s.size == 4) {
      e.real = static_cast<double>(std::bit_cast<float>(static_cast<std::uint32_t>(bits)));
    } else {
      e.real = std::bit_cast<double>(bits);
    }
    e.integer_ok = false;
  } else if (s.kind == Kind::Unsigned) {
    e.integer_ok = bits <= static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max());
    e.integer = static_cast<std::int64_t>(bits);
    e.real = static_cast<double>(bits);
  } else {
    // Sign-extend from s.size bytes.
    const unsigned width = static_cast<unsigned>(8 * s.size);
    std::uint64_t v = bits;
    if (width < 64 && (v >> (width - 1)) & 1u) v |= ~std::uint64_t{0} << width;
    e.integer = static_cast<std::int64_t>(v);
    e.real = static_cast<double>(e.integer);
  }
  return e;
}

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; }

template <class Fn>
void for_each_token(std::string_view text, Fn&& fn) {
  std::size_t i = 0;
  while (i < text.size()) {
    while (i < text.size() && is_space(text[i])) ++i;
    if (i >= text.size()) break;
    std::size_t j = i;
    while (j < text.size() && !is_space(text[j])) ++j;
    fn(text.substr(i, j - i));
    i = j;
  }
}

// The bytes of a binary or appended array (header stripped, inflated).
std::vector<unsigned char> binary_bytes(Context& ctx, pugi::xml_node array, std::string_view format) {
  if (format == "binary") {
    Base64Reader in(array.text().get());
    return read_payload(in, ctx, array);
  }
  if (!ctx.has_appended) fail(ctx, array, "format=\"appended\" but the file has no <AppendedData>");
  const std::string_view offset_text = array.attribute("offset").value();
  std::uint64_t offset = 0;
  const auto [ptr, ec] = std::from_chars(offset_text.data(), offset_text.data() + offset_text.size(), offset);
  if (offset_text.empty() || ec != std::errc() || ptr != offset_text.data() + offset_text.size()) {
    fail(
        ctx, array,
        "format=\"appended\" needs an offset=\"N\" attribute (a byte count), got \"" + std::string(offset_text) + "\"");
  }
  if (offset > ctx.appended.size()) {
    fail(ctx, array,
         "offset " + std::to_string(offset) + " is past the end of <AppendedData> (" +
             std::to_string(ctx.appended.size()) + (ctx.appended_base64 ? " characters)" : " bytes)"));
  }
  const std::string_view tail = ctx.appended.substr(static_cast<std::size_t>(offset));
  if (ctx.appended_base64) {
    Base64Reader in(tail);
    return read_payload(in, ctx, array);
  }
  RawReader in(tail);
  return read_payload(in, ctx, array);
}

int components_of(const Context& ctx, pugi::xml_node array) {
  const auto attr = array.attribute("NumberOfComponents");
  if (!attr) return 1;
  const std::string_view text = attr.value();
  int n = 0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), n);
  if (ec != std::errc() || ptr != text.data() + text.size() || n < 1) {
    fail(ctx, array, "NumberOfComponents must be a positive integer, got \"" + std::string(text) + "\"");
  }
  return n;
}

std::string_view format_of(const Context& ctx, pugi::xml_node array) {
  const std::string_view format = array.attribute("format") ? array.attribute("format").value() : "ascii";
  if (format != "ascii" && format != "binary" && format != "appended") {
    fail(ctx, array,
         "unsupported DataArray format \"" + std::string(format) + "\": expected ascii, binary or appended");
  }
  return format;
}

// Real-valued arrays (points, normals). Float32 values come back as the float the file holds.
std::vector<double> read_reals(Context& ctx, pugi::xml_node array) {
  const Scalar& s = scalar_of(ctx, array);
  const std::string_view format = format_of(ctx, array);
  std::vector<double> values;
  if (format == "ascii") {
    for_each_token(array.text().get(), [&](std::string_view token) {
      double v = 0.0;
      const auto [ptr, ec] = std::from_chars(token.data(), token.data() + token.size(), v);
      if (ec != std::errc() || ptr != token.data() + token.size()) {
        // Slow path: a leading '+', inf/nan spellings, out-of-range values.
        const auto parsed = parse_double(token);
        if (!parsed) fail(ctx, array, "expected a number, got \"" + std::string(token.substr(0, 40)) + "\"");
        v = *parsed;
      }
      if (s.kind == Kind::Float && s.size == 4) {
        // Round as VTK stores it; out-of-range values become infinite (rejected by the caller).
        v = std::abs(v) > std::numeric_limits<float>::max() ? v * std::numeric_limits<double>::infinity()
                                                            : static_cast<double>(static_cast<float>(v));
      }
      values.push_back(v);
    });
    return values;
  }
  const auto bytes = binary_bytes(ctx, array, format);
  if (bytes.size() % s.size != 0) {
    fail(ctx, array,
         "binary data of " + std::to_string(bytes.size()) + " bytes is not a whole number of " + std::string(s.name) +
             " values");
  }
  values.resize(bytes.size() / s.size);
  for (std::size_t i = 0; i < values.size(); ++i)
    values[i] = element_at(bytes.data() + i * s.size, s, ctx.big_endian).real;
  return values;
}

// Integer arrays (connectivity, offsets).
std::vector<std::int64_t> read_integers(Context& ctx, pugi::xml_node array) {
  const Scalar& s = scalar_of(ctx, array);
  if (s.kind == Kind::Float) {
    fail(ctx, array, "expected an integer type for this array, got " + std::string(s.name));
  }
  const std::string_view format = format_of(ctx, array);
  std::vector<std::int64_t> values;
  if (format == "ascii") {
    for_each_token(array.text().get(), [&](std::string_view token) {
      std::string_view digits = token;
      if (digits.size() > 1 && digits.front() == '+') digits.remove_prefix(1);
      std::int64_t v = 0;
      const auto [ptr, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), v);
      if (ec != std::errc() || ptr != digits.data() + digits.size()) {
        fail(ctx, array, "expected an integer, got \"" + std::string(token.substr(0, 40)) + "\"");
      }
      values.push_back(v);
    });
    return values;
  }
  const auto bytes = binary_bytes(ctx, array, format);
  if (bytes.size() % s.size != 0) {
    fail(ctx, array,
         "binary data of " + std::to_string(bytes.size()) + " bytes is not a whole number of " + std::string(s.name) +
             " values");
  }
  values.resize(bytes.size() / s.size);
  for (std::size_t i = 0; i < values.size(); ++i) {
    const Element e = element_at(bytes.data() + i * s.size, s, ctx.big_endian);
    if (!e.integer_ok)
      fail(ctx, array, "value " + std::to_string(static_cast<std::uint64_t>(e.integer)) + " is too large");
    values[i] = e.integer;
  }
  return values;
}

// ---------------------------------------------------------------------------------------------
// Structure.

std::uint64_t count_attribute(const Context& ctx, pugi::xml_node node, const char* name) {
  const auto attr = node.attribute(name);
  if (!attr) return 0;
  const std::string_view text = trim(attr.value());
  std::uint64_t n = 0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), n);
  if (text.empty() || ec != std::errc() || ptr != text.data() + text.size()) {
    fail(ctx, node, std::string(name) + " must be a non-negative integer, got \"" + std::string(attr.value()) + "\"");
  }
  return n;
}

pugi::xml_node named_array(pugi::xml_node parent, std::string_view name) {
  for (auto a : parent.children("DataArray")) {
    if (name == a.attribute("Name").value()) return a;
  }
  return {};
}

// Appends the triangles of Polys (strips = false) or Strips (strips = true) of one piece.
void read_cells(Context& ctx, pugi::xml_node piece, const char* element, const char* count_name, bool strips,
                std::int64_t num_points, int index_base, std::vector<int>& triangles) {
  const std::uint64_t count = count_attribute(ctx, piece, count_name);
  const auto cells = piece.child(element);
  if (!cells) {
    if (count > 0)
      fail(ctx, piece, std::string(count_name) + "=" + std::to_string(count) + " but there is no <" + element + ">");
    return;
  }
  const auto conn_node = named_array(cells, "connectivity");
  const auto offs_node = named_array(cells, "offsets");
  if (!conn_node || !offs_node) {
    if (count == 0) return;
    fail(ctx, cells, std::string("expected DataArrays named \"connectivity\" and \"offsets\""));
  }
  const auto offsets = read_integers(ctx, offs_node);
  const auto conn = read_integers(ctx, conn_node);
  // VTK writes one end offset per cell; accept also the begin/end layout (a leading 0 and one
  // extra entry) that newer VTK uses in memory, in case a writer emits it.
  std::size_t first = 0;
  if (offsets.size() == count + 1 && !offsets.empty() && offsets[0] == 0) {
    first = 1;
  } else if (offsets.size() != count) {
    fail(ctx, offs_node,
         "expected " + std::to_string(count) + " offsets (" + count_name + "), got " + std::to_string(offsets.size()));
  }
  for (std::size_t i = 0; i < conn.size(); ++i) {
    if (conn[i] < 0 || conn[i] >= num_points) {
      fail(ctx, conn_node,
           "point index " + std::to_string(conn[i]) + " (entry " + std::to_string(i) +
               ") is out of range: the piece has " + std::to_string(num_points) + " points");
    }
  }
  std::int64_t begin = 0;
  std::size_t needed = 0;
  for (std::size_t c = first; c < offsets.size(); ++c) {
    const std::int64_t end = offsets[c];
    if (end < begin || end > static_cast<std::int64_t>(conn.size())) {
      fail(ctx, offs_node,
           "offset " + std::to_string(end) + " (entry " + std::to_string(c) +
               ") must be at least the previous offset (" + std::to_string(begin) +
               ") and at most the connectivity's length (" + std::to_string(conn.size()) + ")");
    }
    if (end - begin >= 3) needed += static_cast<std::size_t>(end - begin - 2);
    begin = end;
  }
  triangles.reserve(triangles.size() + 3 * needed);
  begin = 0;
  for (std::size_t c = first; c < offsets.size(); ++c) {
    const std::int64_t end = offsets[c];
    const auto at = [&](std::int64_t k) { return index_base + static_cast<int>(conn[static_cast<std::size_t>(k)]); };
    for (std::int64_t k = begin + 2; k < end; ++k) {
      if (!strips) {
        triangles.insert(triangles.end(), {at(begin), at(k - 1), at(k)});
      } else if ((k - begin) % 2 == 0) {  // strip triangle i = k - begin - 2, even: (i, i+1, i+2)
        triangles.insert(triangles.end(), {at(k - 2), at(k - 1), at(k)});
      } else {  // odd: (i+1, i, i+2), keeping a consistent orientation
        triangles.insert(triangles.end(), {at(k - 1), at(k - 2), at(k)});
      }
    }
    begin = end;
  }
}

// The PointData array holding normals: the one the Normals attribute names, else "Normals".
pugi::xml_node normals_array(pugi::xml_node piece) {
  const auto point_data = piece.child("PointData");
  if (!point_data) return {};
  if (const auto attr = point_data.attribute("Normals"); attr) {
    if (auto a = named_array(point_data, attr.value())) return a;
  }
  return named_array(point_data, "Normals");
}

}  // namespace

TriangleMesh parse_vtp(std::string_view bytes, const std::filesystem::path& name) {
  // Raw appended data is not XML: cut it out before parsing and keep a view of it. It starts
  // after the first '_' following <AppendedData ...> and ends at the last </AppendedData>.
  std::string xml_text;
  std::string_view appended;
  bool has_appended = false;
  if (const auto tag = bytes.find("<AppendedData"); tag != std::string_view::npos) {
    const auto gt = bytes.find('>', tag);
    if (gt == std::string_view::npos) throw_in_file(name, "the <AppendedData> tag is not closed with '>'");
    if (bytes[gt - 1] == '/') {
      xml_text.assign(bytes);
    } else {
      const auto close = bytes.rfind("</AppendedData>");
      if (close == std::string_view::npos || close < gt) throw_in_file(name, "<AppendedData> has no </AppendedData>");
      const auto underscore = bytes.find('_', gt + 1);
      if (underscore == std::string_view::npos || underscore >= close ||
          !trim(bytes.substr(gt + 1, underscore - gt - 1)).empty()) {
        throw_in_file(name, "expected '_' at the start of <AppendedData>'s content");
      }
      appended = bytes.substr(underscore + 1, close - underscore - 1);
      has_appended = true;
      xml_text.reserve(gt + 1 + (bytes.size() - close));
      xml_text.append(bytes.substr(0, gt + 1));
      xml_text.append(bytes.substr(close));
    }
  } else {
    xml_text.assign(bytes);
  }

  const auto doc = xml::parse(std::move(xml_text), name);
  Context ctx(*doc);
  const auto root = doc->doc.child("VTKFile");
  if (!root) throw_in_file(name, "expected a VTK XML file (root element <VTKFile>)");
  const std::string_view type = root.attribute("type").value();
  if (type != "PolyData") {
    fail(ctx, root, "expected type=\"PolyData\" (a .vtp file), got type=\"" + std::string(type) + "\"");
  }
  const std::string_view order = root.attribute("byte_order") ? root.attribute("byte_order").value() : "LittleEndian";
  if (order == "BigEndian") {
    ctx.big_endian = true;
  } else if (order != "LittleEndian") {
    fail(ctx, root, "byte_order must be LittleEndian or BigEndian, got \"" + std::string(order) + "\"");
  }
  const std::string_view header = root.attribute("header_type") ? root.attribute("header_type").value() : "UInt32";
  if (header == "UInt64") {
    ctx.header_size = 8;
  } else if (header != "UInt32") {
    fail(ctx, root, "header_type must be UInt32 or UInt64, got \"" + std::string(header) + "\"");
  }
  // What a file of this size can decode to, and never more than kMaxDecodedBytes (a 1 GiB zlib
  // block in a small file was an out-of-memory exit 1).
  ctx.budget = std::min((static_cast<std::uint64_t>(bytes.size()) + 1) * kMaxInflateRatio, kMaxDecodedBytes);
  ctx.compressor = root.attribute("compressor").value();  // checked only where binary data needs it
  if (has_appended) {
    ctx.appended_node = root.child("AppendedData");
    if (!ctx.appended_node) throw_in_file(name, "<AppendedData> must be a child of <VTKFile>");
    const std::string_view encoding = ctx.appended_node.attribute("encoding").value();
    if (encoding == "base64") {
      ctx.appended_base64 = true;
    } else if (encoding != "raw") {
      fail(ctx, ctx.appended_node, "encoding must be raw or base64, got \"" + std::string(encoding) + "\"");
    }
    ctx.has_appended = true;
    ctx.appended = appended;
  }

  const auto poly = root.child("PolyData");
  if (!poly) fail(ctx, root, "expected a <PolyData> element");

  std::vector<double> vertices, normals;
  std::vector<int> triangles;
  bool all_normals = true;
  for (auto piece : poly.children("Piece")) {
    const std::uint64_t num_points = count_attribute(ctx, piece, "NumberOfPoints");
    const std::size_t base = vertices.size() / 3;
    if (num_points > static_cast<std::uint64_t>(std::numeric_limits<int>::max()) - base) {
      fail(ctx, piece, "too many points (" + std::to_string(num_points) + ")");
    }
    if (num_points > 0) {
      const auto points = piece.child("Points").child("DataArray");
      if (!points) fail(ctx, piece, "NumberOfPoints > 0 but there is no <Points><DataArray>");
      if (components_of(ctx, points) != 3) fail(ctx, points, "points need NumberOfComponents=\"3\"");
      const auto values = read_reals(ctx, points);
      if (values.size() != 3 * num_points) {
        fail(ctx, points,
             "expected 3 x NumberOfPoints = " + std::to_string(3 * num_points) + " values, got " +
                 std::to_string(values.size()));
      }
      for (std::size_t i = 0; i < values.size(); ++i) {
        if (!std::isfinite(values[i])) {
          fail(ctx, points, "point " + std::to_string(i / 3) + " has a coordinate that is not finite");
        }
      }
      vertices.insert(vertices.end(), values.begin(), values.end());

      const auto normals_node = normals_array(piece);
      if (normals_node) {
        if (components_of(ctx, normals_node) != 3) fail(ctx, normals_node, "normals need NumberOfComponents=\"3\"");
        const auto n = read_reals(ctx, normals_node);
        if (n.size() != 3 * num_points) {
          fail(ctx, normals_node,
               "expected 3 x NumberOfPoints = " + std::to_string(3 * num_points) + " normal components, got " +
                   std::to_string(n.size()));
        }
        // Normals are optional data: non-finite ones (degenerate faces) drop them, not the mesh.
        if (std::all_of(n.begin(), n.end(), [](double x) { return std::isfinite(x); })) {
          normals.insert(normals.end(), n.begin(), n.end());
        } else {
          all_normals = false;
        }
      } else {
        all_normals = false;
      }
    }
    const auto np = static_cast<std::int64_t>(num_points);
    const int index_base = static_cast<int>(base);
    read_cells(ctx, piece, "Polys", "NumberOfPolys", false, np, index_base, triangles);
    read_cells(ctx, piece, "Strips", "NumberOfStrips", true, np, index_base, triangles);
  }

  TriangleMesh mesh;
  const auto nv = static_cast<Eigen::Index>(vertices.size() / 3);
  mesh.vertices = Eigen::Map<const MatrixX3dR>(vertices.data(), nv, 3);
  mesh.triangles = Eigen::Map<const MatrixX3iR>(triangles.data(), static_cast<Eigen::Index>(triangles.size() / 3), 3);
  if (all_normals && nv > 0) {
    mesh.normals = Eigen::Map<const MatrixX3dR>(normals.data(), nv, 3);
  } else {
    mesh.normals.resize(0, 3);
  }
  return mesh;
}

TriangleMesh read_vtp(const std::filesystem::path& file) { return parse_vtp(read_file_bytes(file), file); }

}  // namespace osimskin::io
