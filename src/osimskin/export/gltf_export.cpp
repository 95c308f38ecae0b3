#include "osimskin/export/gltf_export.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>

#include <Eigen/Geometry>

#include "osimskin/geometry/vertex_normals.hpp"
#include "osimskin/muscle/colour_space.hpp"
#include "osimskin/osim/kinematics.hpp"

namespace osimskin::exporter {

namespace {

using gltf::Document;
using nlohmann::json;
constexpr int kModeLines = 1;
constexpr int kModeTriangles = 4;

// Column-major 4x4, as glTF stores matrices.
void append_column_major(const RigidTransform& x, std::vector<float>& out) {
  const Eigen::Matrix4d m = x.matrix();
  for (int c = 0; c < 4; ++c) {
    for (int r = 0; r < 4; ++r) out.push_back(static_cast<float>(m(r, c)));
  }
}

// Unit quaternion (x, y, z, w), glTF's order.
Eigen::Vector4d quaternion_xyzw(const Eigen::Matrix3d& r) {
  Eigen::Quaterniond q(r);
  q.normalize();
  return {q.x(), q.y(), q.z(), q.w()};
}

json node_trs(const RigidTransform& x) {
  json n = json::object();
  if (!x.translation.isZero(0.0)) n["translation"] = {x.translation.x(), x.translation.y(), x.translation.z()};
  const Eigen::Vector4d q = quaternion_xyzw(x.rotation);
  if (std::abs(q.w() - 1.0) > 1e-12) n["rotation"] = {q.x(), q.y(), q.z(), q.w()};
  return n;
}

int parent_body(const osim::Model& model, std::size_t b) {
  const int j = model.bodies[b].joint;
  return j < 0 ? -1 : model.joints[static_cast<std::size_t>(j)].parent_body;
}

// X_parent^-1 X_b: body b's frame in its parent body's frame.
RigidTransform local_transform(const osim::Model& model, std::span<const RigidTransform> x_gb, std::size_t b) {
  const int p = parent_body(model, b);
  return p < 0 ? x_gb[b] : x_gb[static_cast<std::size_t>(p)].inverse() * x_gb[b];
}

std::array<float, 3> to_linear(const std::array<float, 3>& srgb) {
  return {static_cast<float>(muscle::srgb_decode(srgb[0])), static_cast<float>(muscle::srgb_decode(srgb[1])),
          static_cast<float>(muscle::srgb_decode(srgb[2]))};
}

int add_material(Document& d, const std::string& name, const std::array<float, 3>& linear, double roughness) {
  auto& mats = d.json["materials"];
  if (!mats.is_array()) mats = json::array();
  mats.push_back({{"name", name},
                  {"pbrMetallicRoughness",
                   {{"baseColorFactor", {linear[0], linear[1], linear[2], 1.0}},
                    {"metallicFactor", 0.0},
                    {"roughnessFactor", roughness}}}});
  return static_cast<int>(mats.size()) - 1;
}

int add_node(Document& d, json node) {
  d.json["nodes"].push_back(std::move(node));
  return static_cast<int>(d.json["nodes"].size()) - 1;
}

int add_mesh(Document& d, json mesh) {
  d.json["meshes"].push_back(std::move(mesh));
  return static_cast<int>(d.json["meshes"].size()) - 1;
}

// Indices of a triangle mesh, 16-bit where they fit.
int add_triangle_indices(Document& d, const MatrixX3iR& tri, std::size_t vertex_count, bool meshopt) {
  const std::size_t n = static_cast<std::size_t>(tri.rows()) * 3;
  std::vector<std::uint32_t> idx(tri.data(), tri.data() + n);
  const bool small = vertex_count < 65536;
  int view;
  if (meshopt) {
    view = d.add_meshopt_triangle_view(idx, vertex_count, small ? 2 : 4);
  } else if (small) {
    std::vector<std::uint16_t> s(idx.begin(), idx.end());
    view = d.add_view(std::as_bytes(std::span<const std::uint16_t>(s)), gltf::kElementArrayBuffer);
  } else {
    view = d.add_view(std::as_bytes(std::span<const std::uint32_t>(idx)), gltf::kElementArrayBuffer);
  }
  return d.add_accessor(view, small ? gltf::kUnsignedShort : gltf::kUnsignedInt, n, "SCALAR");
}

// A vertex stream of floats (VEC3 / VEC4), optionally meshopt-compressed.
int add_vertex_floats(Document& d, std::span<const float> v, int width, bool meshopt, bool min_max) {
  const char* type = width == 3 ? "VEC3" : width == 4 ? "VEC4" : "VEC2";
  if (!meshopt) return d.add_floats(v, type, gltf::kArrayBuffer, min_max);
  json mn = nullptr, mx = nullptr;
  if (min_max && !v.empty()) {
    std::vector<float> lo(v.begin(), v.begin() + width), hi = lo;
    for (std::size_t i = 0; i < v.size(); ++i) {
      lo[i % static_cast<std::size_t>(width)] = std::min(lo[i % static_cast<std::size_t>(width)], v[i]);
      hi[i % static_cast<std::size_t>(width)] = std::max(hi[i % static_cast<std::size_t>(width)], v[i]);
    }
    mn = lo;
    mx = hi;
  }
  const int view = d.add_meshopt_attribute_view(v.data(), v.size() / static_cast<std::size_t>(width),
                                                4 * static_cast<std::size_t>(width), gltf::kArrayBuffer);
  return d.add_accessor(view, gltf::kFloat, v.size() / static_cast<std::size_t>(width), type, false, mn, mx);
}

// Sparse VEC3 float deltas: only the entries whose largest component exceeds `eps`; an
// accessor with no data (all zeros) when none does.
int add_sparse_vec3(Document& d, std::span<const float> delta, float eps, bool meshopt) {
  const std::size_t n = delta.size() / 3;
  std::vector<std::uint32_t> idx;
  std::vector<float> val;
  for (std::size_t i = 0; i < n; ++i) {
    const float m = std::max({std::abs(delta[3 * i]), std::abs(delta[3 * i + 1]), std::abs(delta[3 * i + 2])});
    if (m <= eps) continue;
    idx.push_back(static_cast<std::uint32_t>(i));
    val.insert(val.end(), delta.begin() + static_cast<std::ptrdiff_t>(3 * i),
               delta.begin() + static_cast<std::ptrdiff_t>(3 * i + 3));
  }
  const int a = d.add_accessor(-1, gltf::kFloat, n, "VEC3");
  if (idx.empty()) return a;
  const int iv = meshopt ? d.add_meshopt_attribute_view(idx.data(), idx.size(), 4)
                         : d.add_view(std::as_bytes(std::span<const std::uint32_t>(idx)));
  const int vv = meshopt ? d.add_meshopt_attribute_view(val.data(), idx.size(), 12)
                         : d.add_view(std::as_bytes(std::span<const float>(val)));
  d.json["accessors"][static_cast<std::size_t>(a)]["sparse"] = {
      {"count", idx.size()},
      {"indices", {{"bufferView", iv}, {"componentType", gltf::kUnsignedInt}}},
      {"values", {{"bufferView", vv}}}};
  return a;
}

// A small sphere (radius 1) for the markers: an octahedron subdivided twice, on the unit sphere.
void unit_sphere(std::vector<float>& v, MatrixX3iR& f) {
  std::vector<Eigen::Vector3d> p{{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  std::vector<std::array<int, 3>> t{{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4},
                                    {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  for (int level = 0; level < 2; ++level) {
    std::vector<std::array<int, 3>> next;
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      if (auto it = mid.find(key); it != mid.end()) return it->second;
      p.push_back((p[static_cast<std::size_t>(a)] + p[static_cast<std::size_t>(b)]).normalized());
      return mid[key] = static_cast<int>(p.size()) - 1;
    };
    for (const auto& tr : t) {
      const int ab = midpoint(tr[0], tr[1]), bc = midpoint(tr[1], tr[2]), ca = midpoint(tr[2], tr[0]);
      next.push_back({tr[0], ab, ca});
      next.push_back({ab, tr[1], bc});
      next.push_back({ca, bc, tr[2]});
      next.push_back({ab, bc, ca});
    }
    t = std::move(next);
  }
  v.clear();
  for (const auto& q : p)
    v.insert(v.end(), {static_cast<float>(q.x()), static_cast<float>(q.y()), static_cast<float>(q.z())});
  f.resize(static_cast<Eigen::Index>(t.size()), 3);
  for (std::size_t i = 0; i < t.size(); ++i) f.row(static_cast<Eigen::Index>(i)) << t[i][0], t[i][1], t[i][2];
}

}  // namespace

void vertex_normals(std::span<const float> p, const MatrixX3iR& tri, std::span<float> n) {
  geometry::vertex_normals(p, std::span<const int>(tri.data(), static_cast<std::size_t>(tri.size())), n);
  for (std::size_t v = 0; v < n.size() / 3; ++v) {
    if (n[3 * v] == 0.0f && n[3 * v + 1] == 0.0f && n[3 * v + 2] == 0.0f)
      n[3 * v + 1] = 1.0f;  // glTF wants unit normals
  }
}

gltf::Document build_gltf(const ExportScene& s, const GltfOptions& o) {
  if (!s.model || !s.body) throw std::invalid_argument("build_gltf: no model or body");
  const osim::Model& model = *s.model;
  const fit::FittedBody& body = *s.body;
  const std::size_t nb = model.bodies.size(), k_count = s.times.size(), nv = body.vertex_count();
  if (k_count == 0 || s.x_gb.size() != k_count * nb)
    throw std::invalid_argument("build_gltf: x_gb must hold K x bodies transforms");
  if (body.bind.size() != nb)
    throw std::invalid_argument("build_gltf: the body's bind transforms do not match the model");
  const bool baked = o.form == GltfForm::baked;
  if (baked && s.baked.size() != k_count * nv * 3)
    throw std::invalid_argument("build_gltf: baked needs K x V x 3 positions");
  const MuscleActivity* act = s.activity;
  if (act && (static_cast<std::size_t>(act->activations.rows()) != k_count ||
              static_cast<std::size_t>(act->activations.cols()) != model.muscles.size() ||
              act->influence.vertex_count() != nv)) {
    throw std::invalid_argument("build_gltf: activations must be K x muscles and influences V");
  }
  const bool meshopt = o.meshopt;

  Document d;
  d.json["asset"]["generator"] = "osimskin " OSIMSKIN_VERSION;

  const muscle::ColourOptions colours = act ? act->colours : muscle::ColourOptions{};
  const int skin_material =
      add_material(d, "skin", act ? std::array<float, 3>{1, 1, 1} : to_linear(colours.skin), 0.65);
  const int bone_material = add_material(d, "bone", to_linear({0.90f, 0.87f, 0.78f}), 0.5);
  const int marker_material = add_material(d, "marker", to_linear({1.0f, 0.35f, 0.75f}), 0.4);
  const int line_material = add_material(d, "muscle line", {1, 1, 1}, 0.8);

  // --- Skeleton: node b is body b, posed at q0 (the bind pose) by default.
  const std::span<const RigidTransform> bind(body.bind);
  std::vector<json> body_nodes(nb);
  for (std::size_t b = 0; b < nb; ++b) {
    body_nodes[b] = node_trs(local_transform(model, bind, b));
    body_nodes[b]["name"] = model.bodies[b].name;
  }
  for (std::size_t b = 0; b < nb; ++b) add_node(d, body_nodes[b]);
  auto add_child = [&](std::size_t parent, int child) {
    auto& n = d.json["nodes"][parent];
    if (!n.contains("children")) n["children"] = json::array();
    n["children"].push_back(child);
  };
  for (std::size_t b = 1; b < nb; ++b)
    add_child(static_cast<std::size_t>(std::max(0, parent_body(model, b))), static_cast<int>(b));

  std::vector<float> ibm;
  ibm.reserve(16 * nb);
  for (std::size_t b = 0; b < nb; ++b) append_column_major(body.bind[b].inverse(), ibm);
  const int ibm_accessor = d.add_floats(ibm, "MAT4");
  json joints = json::array();
  for (std::size_t b = 0; b < nb; ++b) joints.push_back(b);
  d.json["skins"] = json::array(
      {{{"name", "opensim bodies"}, {"joints", joints}, {"inverseBindMatrices", ibm_accessor}, {"skeleton", 0}}});

  // --- Per-sample skin colours (the fallback) and the intensities behind them.
  std::vector<float> base_colour;                // V x 3 linear
  std::vector<std::vector<float>> colour_delta;  // per sample V x 3 linear deltas
  if (act) {
    const muscle::ColourRamp ramp = muscle::colour_ramp(colours);
    const auto skin_lin = to_linear(ramp(0.0f));
    base_colour.resize(3 * nv);
    for (std::size_t v = 0; v < nv; ++v)
      std::copy(skin_lin.begin(), skin_lin.end(), base_colour.begin() + static_cast<std::ptrdiff_t>(3 * v));
    if (o.colour_fallback) {
      std::vector<float> intensity(nv), rgb(3 * nv);
      std::vector<double> a(model.muscles.size());
      colour_delta.resize(k_count);
      for (std::size_t k = 0; k < k_count; ++k) {
        for (std::size_t m = 0; m < a.size(); ++m)
          a[m] = act->activations(static_cast<Eigen::Index>(k), static_cast<Eigen::Index>(m));
        muscle::skin_intensity(act->influence, a, act->intensity, intensity);
        muscle::skin_colours(intensity, ramp, rgb);
        auto& delta = colour_delta[k];
        delta.resize(3 * nv);
        for (std::size_t i = 0; i < 3 * nv; ++i)
          delta[i] = static_cast<float>(muscle::srgb_decode(rgb[i])) - base_colour[i];
      }
    }
  }
  const bool colour_targets = !colour_delta.empty();

  // --- The skin mesh.
  std::vector<float> rest(3 * nv), rest_normals(3 * nv);
  for (std::size_t v = 0; v < nv; ++v) {
    for (int c = 0; c < 3; ++c)
      rest[3 * v + static_cast<std::size_t>(c)] =
          static_cast<float>(body.rest_vertices(static_cast<Eigen::Index>(v), c));
  }
  vertex_normals(rest, body.triangles, rest_normals);
  json prim{{"mode", kModeTriangles}, {"material", skin_material}, {"attributes", json::object()}};
  prim["indices"] = add_triangle_indices(d, body.triangles, nv, meshopt);
  json targets = json::array();
  json skin_node{{"name", "skin"}};
  if (!baked) {
    prim["attributes"]["POSITION"] = add_vertex_floats(d, rest, 3, meshopt, true);
    prim["attributes"]["NORMAL"] = add_vertex_floats(d, rest_normals, 3, meshopt, false);
    std::vector<std::uint8_t> j8(4 * nv);
    std::vector<std::uint16_t> j16(4 * nv);
    std::vector<float> w(4 * nv);
    for (std::size_t v = 0; v < nv; ++v) {
      float sum = 0;
      for (int k = 0; k < 4; ++k) {
        const int jb = body.weight_bodies(static_cast<Eigen::Index>(v), k);
        const float wv = jb < 0 ? 0.0f : body.weight_values(static_cast<Eigen::Index>(v), k);
        j8[4 * v + static_cast<std::size_t>(k)] = static_cast<std::uint8_t>(std::max(0, jb));
        j16[4 * v + static_cast<std::size_t>(k)] = static_cast<std::uint16_t>(std::max(0, jb));
        w[4 * v + static_cast<std::size_t>(k)] = wv;
        sum += wv;
      }
      for (int k = 0; k < 4; ++k)
        w[4 * v + static_cast<std::size_t>(k)] =
            sum > 0 ? w[4 * v + static_cast<std::size_t>(k)] / sum : (k == 0 ? 1.0f : 0.0f);
    }
    const bool bytes = nb <= 256;
    int jv;
    if (meshopt) {
      jv = bytes ? d.add_meshopt_attribute_view(j8.data(), nv, 4, gltf::kArrayBuffer)
                 : d.add_meshopt_attribute_view(j16.data(), nv, 8, gltf::kArrayBuffer);
    } else {
      jv = bytes ? d.add_view(std::as_bytes(std::span<const std::uint8_t>(j8)), gltf::kArrayBuffer)
                 : d.add_view(std::as_bytes(std::span<const std::uint16_t>(j16)), gltf::kArrayBuffer);
    }
    prim["attributes"]["JOINTS_0"] = d.add_accessor(jv, bytes ? gltf::kUnsignedByte : gltf::kUnsignedShort, nv, "VEC4");
    prim["attributes"]["WEIGHTS_0"] = add_vertex_floats(d, w, 4, meshopt, false);
    skin_node["skin"] = 0;
    if (colour_targets) {
      for (std::size_t k = 0; k < k_count; ++k)
        targets.push_back({{"COLOR_0", add_sparse_vec3(d, colour_delta[k], 1.0f / 2048, meshopt)}});
    }
  } else {
    // Positions quantized to 16 bits on a grid shared by the base and every target, so that
    // base + delta lands exactly on the quantized frame: p = origin + step * (base + delta).
    Eigen::AlignedBox3f box;
    for (std::size_t i = 0; i < nv; ++i) box.extend(Eigen::Vector3f(rest[3 * i], rest[3 * i + 1], rest[3 * i + 2]));
    for (std::size_t i = 0; i < k_count * nv; ++i)
      box.extend(Eigen::Vector3f(s.baked[3 * i], s.baked[3 * i + 1], s.baked[3 * i + 2]));
    const Eigen::Vector3f origin = box.center();
    float reach = (box.max() - origin).maxCoeff();
    for (std::size_t k = 0; k < k_count; ++k) {
      for (std::size_t i = 0; i < 3 * nv; ++i) reach = std::max(reach, std::abs(s.baked[k * 3 * nv + i] - rest[i]));
    }
    const float step = std::max(reach, 1e-6f) / 32000.0f;  // margin under 32767 for the rounding
    auto quantize = [&](const float* p, std::int16_t* q) {
      for (int c = 0; c < 3; ++c) q[c] = static_cast<std::int16_t>(std::lround((p[c] - origin[c]) / step));
      q[3] = 0;
    };
    std::vector<std::int16_t> qbase(4 * nv);
    for (std::size_t v = 0; v < nv; ++v) quantize(&rest[3 * v], &qbase[4 * v]);
    std::vector<std::int8_t> nbase(4 * nv);
    auto snorm8 = [](float x) { return static_cast<std::int8_t>(std::lround(std::clamp(x, -1.0f, 1.0f) * 127.0f)); };
    for (std::size_t v = 0; v < nv; ++v) {
      for (int c = 0; c < 3; ++c)
        nbase[4 * v + static_cast<std::size_t>(c)] = snorm8(rest_normals[3 * v + static_cast<std::size_t>(c)]);
      nbase[4 * v + 3] = 0;
    }
    auto short_min_max = [&](const std::vector<std::int16_t>& q, std::size_t first, json& mn, json& mx) {
      std::array<int, 3> lo{32767, 32767, 32767}, hi{-32768, -32768, -32768};
      for (std::size_t v = 0; v < nv; ++v) {
        for (std::size_t c = 0; c < 3; ++c) {
          lo[c] = std::min<int>(lo[c], q[first + 4 * v + c]);
          hi[c] = std::max<int>(hi[c], q[first + 4 * v + c]);
        }
      }
      mn = lo;
      mx = hi;
    };
    auto view_of = [&](const void* data, std::size_t count, std::size_t stride) {
      return meshopt ? d.add_meshopt_attribute_view(data, count, stride, gltf::kArrayBuffer)
                     : d.add_view(std::span<const std::byte>(static_cast<const std::byte*>(data), count * stride),
                                  gltf::kArrayBuffer, static_cast<int>(stride));
    };
    json mn, mx;
    short_min_max(qbase, 0, mn, mx);
    prim["attributes"]["POSITION"] =
        d.add_accessor(view_of(qbase.data(), nv, 8), gltf::kShort, nv, "VEC3", false, mn, mx);
    prim["attributes"]["NORMAL"] = d.add_accessor(view_of(nbase.data(), nv, 4), gltf::kByte, nv, "VEC3", true);

    // Targets: all samples' deltas in one view per attribute (accessor k at offset k x V).
    std::vector<std::int16_t> qd(4 * nv * k_count);
    std::vector<std::int8_t> nd(4 * nv * k_count);
    std::vector<float> normals(3 * nv);
    std::vector<std::int16_t> qk(4);
    for (std::size_t k = 0; k < k_count; ++k) {
      const float* p = &s.baked[k * 3 * nv];
      vertex_normals(std::span<const float>(p, 3 * nv), body.triangles, normals);
      for (std::size_t v = 0; v < nv; ++v) {
        quantize(p + 3 * v, qk.data());
        for (std::size_t c = 0; c < 3; ++c) {
          qd[k * 4 * nv + 4 * v + c] = static_cast<std::int16_t>(qk[c] - qbase[4 * v + c]);
          nd[k * 4 * nv + 4 * v + c] = snorm8(normals[3 * v + c] - rest_normals[3 * v + c]);
        }
      }
    }
    const int pv = view_of(qd.data(), nv * k_count, 8), nview = view_of(nd.data(), nv * k_count, 4);
    for (std::size_t k = 0; k < k_count; ++k) {
      short_min_max(qd, k * 4 * nv, mn, mx);
      json t{{"POSITION", d.add_accessor(pv, gltf::kShort, nv, "VEC3", false, mn, mx, k * 8 * nv)},
             {"NORMAL", d.add_accessor(nview, gltf::kByte, nv, "VEC3", true, nullptr, nullptr, k * 4 * nv)}};
      if (colour_targets) t["COLOR_0"] = add_sparse_vec3(d, colour_delta[k], 1.0f / 2048, meshopt);
      targets.push_back(std::move(t));
    }
    skin_node["translation"] = {origin.x(), origin.y(), origin.z()};
    skin_node["scale"] = {step, step, step};
    d.use_extension("KHR_mesh_quantization", true);
  }
  if (act) prim["attributes"]["COLOR_0"] = add_vertex_floats(d, base_colour, 3, meshopt, false);
  json skin_mesh{{"name", "skin"}, {"primitives", json::array()}};
  if (!targets.empty()) {
    prim["targets"] = targets;
    json names = json::array(), weights = json::array();
    for (std::size_t k = 0; k < k_count; ++k) {
      names.push_back("t=" + std::to_string(s.time_offset + s.times[k]));
      weights.push_back(k == 0 ? 1.0 : 0.0);
    }
    skin_mesh["weights"] = weights;
    skin_mesh["extras"] = {{"targetNames", names}};
  }
  skin_mesh["primitives"].push_back(std::move(prim));
  const int skin_mesh_index = add_mesh(d, std::move(skin_mesh));
  skin_node["mesh"] = skin_mesh_index;
  const int skin_node_index = add_node(d, skin_node);
  json scene_nodes = json::array({0, skin_node_index});

  // --- Muscle lines: one skinned LINES mesh, each path point rigid on its body, at q0.
  int lines_node = -1;
  std::vector<std::uint16_t> line_muscle;
  if (s.muscle_lines && !model.muscles.empty()) {
    std::vector<float> pos, w;
    std::vector<std::uint8_t> jnt;
    std::vector<std::uint32_t> seg;
    const double* q0 = body.q0.data();
    for (std::size_t m = 0; m < model.muscles.size(); ++m) {
      std::uint32_t first = static_cast<std::uint32_t>(line_muscle.size());
      for (const auto& pt : model.muscles[m].points) {
        if (!osim::path_point_active(pt, q0)) continue;
        const Eigen::Vector3d g = body.bind[static_cast<std::size_t>(pt.body)].apply(osim::path_point_in_body(pt, q0));
        pos.insert(pos.end(), {static_cast<float>(g.x()), static_cast<float>(g.y()), static_cast<float>(g.z())});
        jnt.insert(jnt.end(), {static_cast<std::uint8_t>(pt.body), 0, 0, 0});
        w.insert(w.end(), {1.0f, 0.0f, 0.0f, 0.0f});
        line_muscle.push_back(static_cast<std::uint16_t>(m));
      }
      for (std::uint32_t i = first; i + 1 < line_muscle.size(); ++i) seg.insert(seg.end(), {i, i + 1});
    }
    const std::size_t lv = line_muscle.size();
    if (lv >= 2 && !seg.empty() && nb <= 256) {
      json lp{{"mode", kModeLines}, {"material", line_material}, {"attributes", json::object()}};
      lp["attributes"]["POSITION"] = d.add_floats(pos, "VEC3", gltf::kArrayBuffer, true);
      lp["attributes"]["JOINTS_0"] =
          d.add_accessor(d.add_view(std::as_bytes(std::span<const std::uint8_t>(jnt)), gltf::kArrayBuffer),
                         gltf::kUnsignedByte, lv, "VEC4");
      lp["attributes"]["WEIGHTS_0"] = d.add_floats(w, "VEC4", gltf::kArrayBuffer);
      std::vector<std::uint16_t> seg16(seg.begin(), seg.end());
      lp["indices"] =
          d.add_accessor(d.add_view(std::as_bytes(std::span<const std::uint16_t>(seg16)), gltf::kElementArrayBuffer),
                         gltf::kUnsignedShort, seg16.size(), "SCALAR");
      // Colours as OpenSim draws them: the first sample's, and one COLOR_0 target per sample.
      std::vector<float> lc(3 * lv);
      auto line_rgb = [&](std::size_t k, std::size_t i) {
        const double a = act ? act->activations(static_cast<Eigen::Index>(k), line_muscle[i]) : 0.0;
        return to_linear(muscle::muscle_line_colour(a));
      };
      for (std::size_t i = 0; i < lv; ++i) {
        const auto c = to_linear(muscle::muscle_line_colour(0.0));
        std::copy(c.begin(), c.end(), lc.begin() + static_cast<std::ptrdiff_t>(3 * i));
      }
      lp["attributes"]["COLOR_0"] = d.add_floats(lc, "VEC3", gltf::kArrayBuffer);
      json lmesh{{"name", "muscle lines"}};
      if (act && o.colour_fallback) {
        std::vector<float> all(3 * lv * k_count);
        for (std::size_t k = 0; k < k_count; ++k) {
          for (std::size_t i = 0; i < lv; ++i) {
            const auto c = line_rgb(k, i);
            for (std::size_t ch = 0; ch < 3; ++ch) all[k * 3 * lv + 3 * i + ch] = c[ch] - lc[3 * i + ch];
          }
        }
        const int view = d.add_view(std::as_bytes(std::span<const float>(all)), gltf::kArrayBuffer, 12);
        json lt = json::array(), lw = json::array();
        for (std::size_t k = 0; k < k_count; ++k) {
          lt.push_back(
              {{"COLOR_0", d.add_accessor(view, gltf::kFloat, lv, "VEC3", false, nullptr, nullptr, k * 12 * lv)}});
          lw.push_back(k == 0 ? 1.0 : 0.0);
        }
        lp["targets"] = lt;
        lmesh["weights"] = lw;
      }
      lmesh["primitives"] = json::array({lp});
      lines_node = add_node(d, {{"name", "muscle lines"}, {"mesh", add_mesh(d, lmesh)}, {"skin", 0}});
      scene_nodes.push_back(lines_node);
    }
  }

  // --- Bone meshes, children of their body's node.
  json bone_nodes = json::array();
  for (const auto& bone : s.bones) {
    const std::size_t bv = static_cast<std::size_t>(bone.mesh.vertices.rows());
    if (bv == 0 || bone.mesh.triangles.rows() == 0) continue;
    std::vector<float> p(3 * bv), n(3 * bv);
    for (std::size_t i = 0; i < 3 * bv; ++i) p[i] = static_cast<float>(bone.mesh.vertices.data()[i]);
    vertex_normals(p, bone.mesh.triangles, n);
    json bp{{"mode", kModeTriangles}, {"material", bone_material}, {"attributes", json::object()}};
    bp["attributes"]["POSITION"] = add_vertex_floats(d, p, 3, meshopt, true);
    bp["attributes"]["NORMAL"] = add_vertex_floats(d, n, 3, meshopt, false);
    bp["indices"] = add_triangle_indices(d, bone.mesh.triangles, bv, meshopt);
    const int mesh = add_mesh(d, {{"name", bone.mesh_file}, {"primitives", json::array({bp})}});
    const int node =
        add_node(d, {{"name", "bone:" + model.bodies[static_cast<std::size_t>(bone.body)].name + ":" + bone.mesh_file},
                     {"mesh", mesh}});
    add_child(static_cast<std::size_t>(bone.body), node);
    bone_nodes.push_back(node);
  }

  // --- Markers: a 1 cm sphere on each, children of their body's node.
  json marker_nodes = json::array();
  if (!model.markers.empty()) {
    std::vector<float> sp;
    MatrixX3iR sf;
    unit_sphere(sp, sf);
    for (auto& x : sp) x *= 0.01f;
    std::vector<float> sn(sp.size());
    vertex_normals(sp, sf, sn);
    json mp{{"mode", kModeTriangles}, {"material", marker_material}, {"attributes", json::object()}};
    mp["attributes"]["POSITION"] = d.add_floats(sp, "VEC3", gltf::kArrayBuffer, true);
    mp["attributes"]["NORMAL"] = d.add_floats(sn, "VEC3", gltf::kArrayBuffer);
    mp["indices"] = add_triangle_indices(d, sf, sp.size() / 3, false);
    const int mesh = add_mesh(d, {{"name", "marker"}, {"primitives", json::array({mp})}});
    for (const auto& mk : model.markers) {
      const int node = add_node(d, {{"name", "marker:" + mk.name},
                                    {"mesh", mesh},
                                    {"translation", {mk.location.x(), mk.location.y(), mk.location.z()}}});
      add_child(static_cast<std::size_t>(mk.body), node);
      marker_nodes.push_back(node);
    }
  }

  // --- The animation: TRS of every moving body, weights of the morphing meshes.
  std::vector<float> times(s.times.begin(), s.times.end());
  const int input = d.add_accessor(d.add_view(std::as_bytes(std::span<const float>(times))), gltf::kFloat, k_count,
                                   "SCALAR", false, json::array({times.front()}), json::array({times.back()}));
  json samplers = json::array(), channels = json::array();
  auto add_channel = [&](int node, const char* path, int output) {
    samplers.push_back({{"input", input}, {"output", output}, {"interpolation", "LINEAR"}});
    channels.push_back({{"sampler", samplers.size() - 1}, {"target", {{"node", node}, {"path", path}}}});
  };
  std::vector<float> tr(3 * k_count), rot(4 * k_count);
  for (std::size_t b = 1; b < nb; ++b) {
    Eigen::Vector4d prev(0, 0, 0, 1);
    for (std::size_t k = 0; k < k_count; ++k) {
      const RigidTransform x = local_transform(model, std::span<const RigidTransform>(&s.x_gb[k * nb], nb), b);
      Eigen::Vector4d q = quaternion_xyzw(x.rotation);
      if (k > 0 && q.dot(prev) < 0) q = -q;  // the short way, for viewers that lerp
      prev = q;
      for (int c = 0; c < 3; ++c) tr[3 * k + static_cast<std::size_t>(c)] = static_cast<float>(x.translation[c]);
      for (int c = 0; c < 4; ++c) rot[4 * k + static_cast<std::size_t>(c)] = static_cast<float>(q[c]);
    }
    add_channel(static_cast<int>(b), "translation", d.add_floats(tr, "VEC3"));
    add_channel(static_cast<int>(b), "rotation", d.add_floats(rot, "VEC4"));
  }
  // One-hot weights: sample k's target at full weight at time k, linear in between.
  auto one_hot = [&]() {
    std::vector<float> wv(k_count * k_count, 0.0f);
    for (std::size_t k = 0; k < k_count; ++k) wv[k * k_count + k] = 1.0f;
    return d.add_floats(wv, "SCALAR");
  };
  int one_hot_accessor = -1;
  if (!targets.empty()) add_channel(skin_node_index, "weights", one_hot_accessor = one_hot());
  if (lines_node >= 0 && act && o.colour_fallback)
    add_channel(lines_node, "weights", one_hot_accessor >= 0 ? one_hot_accessor : one_hot());
  d.json["animations"] = json::array({{{"name", "motion"}, {"samplers", samplers}, {"channels", channels}}});

  // --- Muscle activity for our page: what the renderer needs to colour each frame.
  if (act) {
    json muscles = json::array();
    for (std::size_t m = 0; m < model.muscles.size(); ++m) {
      muscles.push_back({{"name", model.muscles[m].name},
                         {"maxIsometricForce", act->influence.max_force[m]},
                         {"shown", act->influence.shown.empty() || act->influence.shown[m]}});
    }
    std::vector<float> av(k_count * model.muscles.size());
    for (std::size_t k = 0; k < k_count; ++k) {
      for (std::size_t m = 0; m < model.muscles.size(); ++m) {
        av[k * model.muscles.size() + m] =
            static_cast<float>(act->activations(static_cast<Eigen::Index>(k), static_cast<Eigen::Index>(m)));
      }
    }
    const auto& inf = act->influence;
    std::vector<std::uint32_t> offsets(inf.offsets.begin(), inf.offsets.end());
    std::vector<std::uint16_t> mus(inf.muscles.begin(), inf.muscles.end());
    if (mus.size() % 2) mus.push_back(0);  // keeps the next view 4-aligned; count below says the real length
    const int off_acc = d.add_accessor(d.add_view(std::as_bytes(std::span<const std::uint32_t>(offsets))),
                                       gltf::kUnsignedInt, offsets.size(), "SCALAR");
    const int mus_acc = d.add_accessor(d.add_view(std::as_bytes(std::span<const std::uint16_t>(mus))),
                                       gltf::kUnsignedShort, inf.muscles.size(), "SCALAR");
    const int w_acc = d.add_floats(inf.weights, "SCALAR");
    const muscle::ColourRamp ramp = muscle::colour_ramp(colours);
    std::vector<float> lut(3 * muscle::kColourMapSize);
    for (std::size_t i = 0; i < muscle::kColourMapSize; ++i) {
      const auto c = ramp(static_cast<float>(i) / static_cast<float>(muscle::kColourMapSize - 1));
      std::copy(c.begin(), c.end(), lut.begin() + static_cast<std::ptrdiff_t>(3 * i));
    }
    const muscle::Legend lg = muscle::legend(colours, act->intensity);
    json gradient = json::array(), ticks = json::array();
    for (const auto& c : lg.gradient) gradient.push_back({c[0], c[1], c[2]});
    for (const auto& [pos, label] : lg.ticks) ticks.push_back({{"position", pos}, {"label", label}});
    json ext{{"version", 1},
             {"node", skin_node_index},
             {"mesh", skin_mesh_index},
             {"source", act->source},
             {"times", input},
             {"timeOffset", s.time_offset},
             {"muscles", muscles},
             {"activations", d.add_floats(av, "SCALAR")},
             {"influence", {{"offsets", off_acc}, {"muscles", mus_acc}, {"weights", w_acc}}},
             {"intensity",
              {{"scale", act->intensity.scale == muscle::IntensityScale::force ? "force" : "activation"},
               {"maxMeasure", act->intensity.max_measure}}},
             {"colour",
              {{"mode", colours.mode == muscle::ColourMode::paper ? "paper" : "map"},
               {"map", colours.map},
               {"skin", {colours.skin[0], colours.skin[1], colours.skin[2]}},
               {"ramp", d.add_floats(lut, "VEC3")}}},
             {"legend", {{"title", lg.title}, {"gradient", gradient}, {"ticks", ticks}}}};
    if (lines_node >= 0) {
      std::vector<std::uint16_t> lm = line_muscle;
      const std::size_t count = lm.size();
      if (lm.size() % 2) lm.push_back(0);
      ext["muscleLines"] = {
          {"node", lines_node},
          {"vertexMuscle", d.add_accessor(d.add_view(std::as_bytes(std::span<const std::uint16_t>(lm))),
                                          gltf::kUnsignedShort, count, "SCALAR")},
          {"colour", "opensim"}};
    }
    d.json["extensions"]["OSIMSKIN_muscle_activity"] = ext;
    d.use_extension("OSIMSKIN_muscle_activity", false);
  }

  json marker_names = json::array();
  for (const auto& mk : model.markers) marker_names.push_back(mk.name);
  d.json["scene"] = 0;
  d.json["scenes"] = json::array(
      {{{"name", model.name},
        {"nodes", scene_nodes},
        {"extras",
         {{"osimskin",
           {{"version", 1},
            {"form", baked ? "baked" : "skinned"},
            {"deform", s.deform},
            {"model", model.name},
            {"motion", s.motion_name},
            {"timeOffset", s.time_offset},
            {"duration", s.times.back()},
            {"samples", k_count},
            {"bodyNodes", joints},
            {"skinNode", skin_node_index},
            {"muscleLinesNode", lines_node < 0 ? json(nullptr) : json(lines_node)},
            {"boneNodes", bone_nodes},
            {"markerNodes", marker_nodes},
            {"markerNames", marker_names},
            {"axes", "OpenSim ground: metres, X forward, Y up, Z right (glTF's axes, no conversion)"}}}}}}});
  return d;
}

}  // namespace osimskin::exporter
