#include "osimskin/export/gltf_document.hpp"

#include <cstring>

#include <gtest/gtest.h>

#include "osimskin/export/web_page.hpp"

namespace osimskin::gltf {
namespace {

TEST(GltfDocument, Base64MatchesRfc4648Vectors) {
  EXPECT_EQ(base64(""), "");
  EXPECT_EQ(base64("f"), "Zg==");
  EXPECT_EQ(base64("fo"), "Zm8=");
  EXPECT_EQ(base64("foo"), "Zm9v");
  EXPECT_EQ(base64("foobar"), "Zm9vYmFy");
}

TEST(GltfDocument, GlbChunksAreAlignedAndSized) {
  Document d;
  const std::vector<float> p{0, 0, 0, 1, 0, 0, 0, 1, 0};
  d.add_floats(p, "VEC3", kArrayBuffer, true);
  const std::vector<std::uint8_t> odd{1, 2, 3};
  d.add_view(std::as_bytes(std::span<const std::uint8_t>(odd)));
  const std::string glb = d.glb();
  std::uint32_t total = 0, json_len = 0;
  std::memcpy(&total, glb.data() + 8, 4);
  std::memcpy(&json_len, glb.data() + 12, 4);
  EXPECT_EQ(total, glb.size());
  EXPECT_EQ(json_len % 4, 0u);
  EXPECT_EQ(glb.size() % 4, 0u);
  const auto j = nlohmann::json::parse(glb.substr(20, json_len));
  EXPECT_EQ(j["bufferViews"][1]["byteOffset"], 36);  // after 36 bytes of floats, 4-aligned
  EXPECT_EQ(j["accessors"][0]["max"][0], 1.0);
  EXPECT_FALSE(j.contains("meshes"));  // empty arrays are left out
}

TEST(GltfDocument, MeshoptViewsPointIntoAFallbackBuffer) {
  Document d;
  std::vector<float> v(3 * 64, 0.5f);
  d.add_meshopt_attribute_view(v.data(), 64, 12, kArrayBuffer);
  const auto j = nlohmann::json::parse(d.gltf_embedded());
  EXPECT_EQ(j["bufferViews"][0]["buffer"], 1);
  EXPECT_EQ(j["bufferViews"][0]["byteLength"], 64 * 12);
  EXPECT_EQ(j["bufferViews"][0]["extensions"]["EXT_meshopt_compression"]["mode"], "ATTRIBUTES");
  EXPECT_TRUE(j["buffers"][1]["extensions"]["EXT_meshopt_compression"]["fallback"].get<bool>());
  EXPECT_EQ(j["extensionsRequired"][0], "EXT_meshopt_compression");
}

TEST(WebPage, FillsTitleAndGlbOnce) {
  const std::string page =
      exporter::fill_page("<t>@@OSIMSKIN_TITLE@@</t><s>@@OSIMSKIN_GLB_BASE64@@</s>", "glTF", "a & b");
  EXPECT_EQ(page, "<t>a &amp; b</t><s>Z2xURg==</s>");
}

}  // namespace
}  // namespace osimskin::gltf
