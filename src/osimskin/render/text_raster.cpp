// stb_truetype text rendering with a per-size glyph cache; see text_raster.hpp.
#include "osimskin/render/text_raster.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <iterator>
#include <map>
#include <mutex>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <vector>

#include <fmt/format.h>
#include <stb_truetype.h>

namespace osimskin::render {

namespace fs = std::filesystem;

namespace {

// Horizontal glyph positions are quantised to 1/kPhases pixel: even spacing at small sizes
// without rasterising every glyph at every fractional offset.
constexpr int kPhases = 4;

struct Font {
  std::vector<unsigned char> bytes;
  stbtt_fontinfo info{};
};

std::shared_ptr<const Font> load_font(const fs::path& file) {
  static std::mutex mutex;
  static std::map<fs::path, std::shared_ptr<const Font>> loaded;
  const std::lock_guard lock(mutex);
  if (const auto it = loaded.find(file); it != loaded.end()) return it->second;
  std::ifstream in(file, std::ios::binary);
  if (!in) {
    throw std::runtime_error(
        fmt::format("cannot open the font '{}' (on Debian it comes with the package "
                    "fonts-dejavu-core: apt-get install fonts-dejavu-core)",
                    file.string()));
  }
  auto font = std::make_shared<Font>();
  font->bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  const int offset = stbtt_GetFontOffsetForIndex(font->bytes.data(), 0);
  if (font->bytes.empty() || offset < 0 || !stbtt_InitFont(&font->info, font->bytes.data(), offset)) {
    throw std::runtime_error(fmt::format("'{}' is not a TrueType font stb_truetype can read", file.string()));
  }
  loaded.emplace(file, font);
  return font;
}

// Decodes one UTF-8 sequence at text[i], advancing i; malformed input gives U+FFFD.
char32_t next_codepoint(std::string_view text, std::size_t& i) {
  const auto byte = [&](std::size_t k) { return static_cast<unsigned char>(text[k]); };
  const unsigned char lead = byte(i++);
  if (lead < 0x80) return lead;
  int extra = 0;
  char32_t cp = 0;
  if ((lead & 0xE0) == 0xC0) {
    extra = 1, cp = lead & 0x1F;
  } else if ((lead & 0xF0) == 0xE0) {
    extra = 2, cp = lead & 0x0F;
  } else if ((lead & 0xF8) == 0xF0) {
    extra = 3, cp = lead & 0x07;
  } else {
    return 0xFFFD;
  }
  for (int k = 0; k < extra; ++k) {
    if (i >= text.size() || (byte(i) & 0xC0) != 0x80) return 0xFFFD;
    cp = (cp << 6) | (byte(i++) & 0x3F);
  }
  return cp > 0x10FFFF ? 0xFFFD : cp;
}

struct Glyph {
  int index = 0;       // in the font
  float advance = 0;   // pixels
  int x0 = 0, y0 = 0;  // bitmap's top-left relative to the pen on the baseline
  int w = 0, h = 0;
  std::vector<std::uint8_t> coverage;  // w * h
};

struct Placed {
  const Glyph* glyph;
  int x;  // bitmap's left column relative to the text's pen origin
};

// 8-bit product a*b/255, rounded.
inline int mul255(int a, int b) {
  const int t = a * b + 128;
  return (t + (t >> 8)) >> 8;
}

}  // namespace

fs::path default_font_path() { return "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf"; }

struct TextRasterizer::Impl {
  std::shared_ptr<const Font> font;
  float pixel_height = 0;
  float scale = 0;
  int ascent = 0, descent = 0;

  mutable std::mutex mutex;
  mutable std::unordered_map<std::uint64_t, Glyph> glyphs;   // (codepoint, phase)
  mutable std::unordered_map<std::uint64_t, float> kerning;  // (glyph, glyph)

  const Glyph& glyph(char32_t cp, int phase) const {
    const std::uint64_t key = (static_cast<std::uint64_t>(cp) << 3) | static_cast<std::uint64_t>(phase);
    if (const auto it = glyphs.find(key); it != glyphs.end()) return it->second;
    Glyph g;
    g.index = stbtt_FindGlyphIndex(&font->info, static_cast<int>(cp));
    int advance = 0, bearing = 0;
    stbtt_GetGlyphHMetrics(&font->info, g.index, &advance, &bearing);
    g.advance = static_cast<float>(advance) * scale;
    const float shift = static_cast<float>(phase) / kPhases;
    int x1 = 0, y1 = 0;
    stbtt_GetGlyphBitmapBoxSubpixel(&font->info, g.index, scale, scale, shift, 0, &g.x0, &g.y0, &x1, &y1);
    g.w = std::max(0, x1 - g.x0);
    g.h = std::max(0, y1 - g.y0);
    g.coverage.assign(static_cast<std::size_t>(g.w) * g.h, 0);
    if (g.w > 0 && g.h > 0) {
      stbtt_MakeGlyphBitmapSubpixel(&font->info, g.coverage.data(), g.w, g.h, g.w, scale, scale, shift, 0, g.index);
    }
    return glyphs.emplace(key, std::move(g)).first->second;
  }

  float kern(int left, int right) const {
    const std::uint64_t key = (static_cast<std::uint64_t>(left) << 32) | static_cast<std::uint32_t>(right);
    if (const auto it = kerning.find(key); it != kerning.end()) return it->second;
    const float k = static_cast<float>(stbtt_GetGlyphKernAdvance(&font->info, left, right)) * scale;
    kerning.emplace(key, k);
    return k;
  }

  // Places the glyphs of `text` (caller holds the mutex); returns the box width and the shift
  // that keeps ink left of the pen origin inside the box.
  int layout(std::string_view text, std::vector<Placed>& placed, int& shift) const {
    placed.clear();
    float pen = 0;
    int ink_left = 0, ink_right = 0;
    int previous = -1;
    for (std::size_t i = 0; i < text.size();) {
      const char32_t cp = next_codepoint(text, i);
      if (cp == '\n' || cp == '\r') continue;  // single line only
      const int index = stbtt_FindGlyphIndex(&font->info, static_cast<int>(cp));
      if (previous >= 0) pen += kern(previous, index);
      const long quarter = std::lround(std::max(0.0f, pen) * kPhases);
      const Glyph& g = glyph(cp, static_cast<int>(quarter % kPhases));
      const int x = static_cast<int>(quarter / kPhases) + g.x0;
      if (g.w > 0) {
        ink_left = std::min(ink_left, x);
        ink_right = std::max(ink_right, x + g.w);
        placed.push_back({&g, x});
      }
      pen += g.advance;
      previous = index;
    }
    shift = -ink_left;
    return std::max(ink_right, static_cast<int>(std::ceil(pen))) - ink_left;
  }
};

TextRasterizer::TextRasterizer(float pixel_height, const fs::path& font) : impl_(std::make_unique<Impl>()) {
  if (!(pixel_height >= 1.0f && pixel_height <= 1000.0f)) {
    throw std::invalid_argument(fmt::format("TextRasterizer: pixel height {} out of range 1..1000", pixel_height));
  }
  impl_->font = load_font(font);
  impl_->pixel_height = pixel_height;
  impl_->scale = stbtt_ScaleForPixelHeight(&impl_->font->info, pixel_height);
  int ascent = 0, descent = 0, gap = 0;
  stbtt_GetFontVMetrics(&impl_->font->info, &ascent, &descent, &gap);
  impl_->ascent = static_cast<int>(std::ceil(static_cast<float>(ascent) * impl_->scale));
  impl_->descent = static_cast<int>(std::ceil(static_cast<float>(-descent) * impl_->scale));
}

TextRasterizer::~TextRasterizer() = default;
TextRasterizer::TextRasterizer(TextRasterizer&&) noexcept = default;
TextRasterizer& TextRasterizer::operator=(TextRasterizer&&) noexcept = default;

int TextRasterizer::ascent() const { return impl_->ascent; }
int TextRasterizer::descent() const { return impl_->descent; }
float TextRasterizer::pixel_height() const { return impl_->pixel_height; }

int TextRasterizer::width(std::string_view text) const {
  thread_local std::vector<Placed> placed;
  int shift = 0;
  const std::lock_guard lock(impl_->mutex);
  return impl_->layout(text, placed, shift);
}

void TextRasterizer::draw(Image& image, int x, int y_baseline, std::string_view text, Rgba8 colour) const {
  if (colour[3] == 0 || image.empty()) return;
  thread_local std::vector<Placed> placed;
  int shift = 0;
  // Held while blending too: the glyph references stay valid while no other thread inserts.
  const std::lock_guard lock(impl_->mutex);
  const int box_width = impl_->layout(text, placed, shift);
  const int box_x0 = std::max(0, x), box_x1 = std::min(image.width, x + box_width);
  const int box_y0 = std::max(0, y_baseline - impl_->ascent);
  const int box_y1 = std::min(image.height, y_baseline + impl_->descent);
  for (const Placed& p : placed) {
    const Glyph& g = *p.glyph;
    const int gx = x + shift + p.x, gy = y_baseline + g.y0;
    const int x0 = std::max(box_x0, gx), x1 = std::min(box_x1, gx + g.w);
    const int y0 = std::max(box_y0, gy), y1 = std::min(box_y1, gy + g.h);
    for (int py = y0; py < y1; ++py) {
      const std::uint8_t* coverage = g.coverage.data() + static_cast<std::size_t>(py - gy) * g.w;
      for (int px = x0; px < x1; ++px) {
        const int a = mul255(coverage[px - gx], colour[3]);
        if (a == 0) continue;
        blend_pixel(image.pixel(px, py), colour, a);
      }
    }
  }
}

const TextRasterizer& shared_text_rasterizer(int pixel_height) {
  static std::mutex mutex;
  static std::map<int, std::unique_ptr<TextRasterizer>> sizes;
  const std::lock_guard lock(mutex);
  auto& slot = sizes[pixel_height];
  if (!slot) slot = std::make_unique<TextRasterizer>(static_cast<float>(pixel_height));
  return *slot;
}

}  // namespace osimskin::render
