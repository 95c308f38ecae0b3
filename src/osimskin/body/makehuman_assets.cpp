// MakeHuman hm08 assets read from their text files: base.obj (Wavefront, read by io::read_obj),
// default.mhskel and default_weights.mhw (JSON), *.target (text lines "index dx dy dz", '#'
// comments), measurement_modifiers.json; and the list of those files.
#include "osimskin/body/makehuman.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <system_error>
#include <unordered_map>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "osimskin/body/makehuman_files.hpp"
#include "osimskin/core/error.hpp"
#include "osimskin/core/parse.hpp"
#include "osimskin/io/obj.hpp"

namespace osimskin::body {

namespace fs = std::filesystem;

int MakeHumanAssets::joint_index(std::string_view name) const {
  for (std::size_t i = 0; i < joint_names.size(); ++i) {
    if (joint_names[i] == name) return static_cast<int>(i);
  }
  return -1;
}

int MakeHumanAssets::measure_index(std::string_view name) const {
  for (std::size_t i = 0; i < measure_names.size(); ++i) {
    if (measure_names[i] == name) return static_cast<int>(i);
  }
  return -1;
}

namespace makehuman_files {

namespace {

constexpr std::array<const char*, 2> kGenders{"female", "male"};
constexpr std::array<const char*, 2> kAges{"young", "old"};
constexpr std::array<const char*, 3> kLevels{"min", "average", "max"};
constexpr std::array<const char*, 2> kHeights{"min", "max"};
constexpr std::array<const char*, 2> kProportions{"uncommon", "ideal"};
constexpr std::array<const char*, 3> kEthnic{"african", "asian", "caucasian"};

void require_asset(const fs::path& file, const char* what) {
  std::error_code ec;
  if (!fs::exists(file, ec)) missing(file, what);
}

}  // namespace

// ---- The asset list -------------------------------------------------------------------------

std::vector<TargetSpec> target_specs(const std::vector<std::string>& measure_names) {
  using Kind = TargetFactors::Kind;
  std::vector<TargetSpec> out;
  for (int g = 0; g < 2; ++g) {
    for (int a = 0; a < 2; ++a) {
      for (int m = 0; m < 3; ++m) {
        for (int w = 0; w < 3; ++w) {
          TargetFactors f;
          f.kind = Kind::universal;
          f.gender = g, f.age = a, f.muscle = m, f.weight = w;
          out.push_back({fmt::format("macrodetails/universal-{}-{}-{}muscle-{}weight", kGenders[g], kAges[a],
                                     kLevels[m], kLevels[w]),
                         f});
        }
      }
    }
  }
  for (int e = 0; e < 3; ++e) {
    for (int g = 0; g < 2; ++g) {
      for (int a = 0; a < 2; ++a) {
        TargetFactors f;
        f.kind = Kind::ethnic;
        f.ethnic = e, f.gender = g, f.age = a;
        out.push_back({fmt::format("macrodetails/{}-{}-{}", kEthnic[e], kGenders[g], kAges[a]), f});
      }
    }
  }
  for (int kind = 0; kind < 2; ++kind) {
    for (int g = 0; g < 2; ++g) {
      for (int a = 0; a < 2; ++a) {
        for (int m = 0; m < 3; ++m) {
          for (int w = 0; w < 3; ++w) {
            for (int x = 0; x < 2; ++x) {
              TargetFactors f;
              f.gender = g, f.age = a, f.muscle = m, f.weight = w;
              std::string name;
              if (kind == 0) {
                f.kind = Kind::height;
                f.height = x;
                name = fmt::format("macrodetails/height/{}-{}-{}muscle-{}weight-{}height", kGenders[g], kAges[a],
                                   kLevels[m], kLevels[w], kHeights[x]);
              } else {
                f.kind = Kind::proportions;
                f.proportions = x;
                name = fmt::format("macrodetails/proportions/{}-{}-{}muscle-{}weight-{}proportions", kGenders[g],
                                   kAges[a], kLevels[m], kLevels[w], kProportions[x]);
              }
              out.push_back({std::move(name), f});
            }
          }
        }
      }
    }
  }
  for (std::size_t m = 0; m < measure_names.size(); ++m) {
    for (int d : {-1, 1}) {
      TargetFactors f;
      f.kind = Kind::measure;
      f.measure = static_cast<int>(m);
      f.direction = d;
      out.push_back({fmt::format("measure/measure-{}-{}", measure_names[m], d < 0 ? "decr" : "incr"), f});
    }
  }
  return out;
}

std::vector<Source> source_files(const std::vector<std::string>& measure_names) {
  std::vector<Source> out{{kBaseObj, "base mesh (base.obj)"},
                          {kSkeleton, "skeleton (default.mhskel)"},
                          {kWeights, "skin weights (default_weights.mhw)"},
                          {kMeasureModifiers, "measure modifiers (measurement_modifiers.json)"}};
  for (const auto& spec : target_specs(measure_names))
    out.push_back({"targets/" + spec.name + ".target", "shape target"});
  return out;
}

void missing(const fs::path& file, const char* what) {
  throw_in_file(file, fmt::format("missing: expected the MakeHuman asset {} here (is this a complete "
                                  "makehuman/makehuman/data folder?)",
                                  what));
}

std::string read_asset(const fs::path& file, const char* what) {
  require_asset(file, what);
  return io::read_file_bytes(file);
}

// ---- Text readers ---------------------------------------------------------------------------

std::vector<std::string> parse_measure_modifiers(const std::string& bytes, const fs::path& file) {
  nlohmann::ordered_json j;
  try {
    j = nlohmann::ordered_json::parse(bytes);
  } catch (const nlohmann::json::exception& e) {
    throw_in_file(file, fmt::format("not valid JSON ({}); expected MakeHuman's modifier list", e.what()));
  }
  std::vector<std::string> names;
  if (!j.is_array()) throw_in_file(file, "expected a JSON array of modifier groups");
  for (const auto& group : j) {
    if (!group.is_object() || !group.contains("modifiers") || !group["modifiers"].is_array()) {
      throw_in_file(file, "expected each group to be an object with a \"modifiers\" array");
    }
    for (const auto& m : group["modifiers"]) {
      if (!m.is_object() || !m.contains("target") || !m["target"].is_string()) continue;
      const std::string target = m["target"].get<std::string>();
      constexpr std::string_view prefix = "measure-";
      if (target.rfind(prefix, 0) != 0) continue;
      const auto text = [&](const char* key) {
        return m.contains(key) && m[key].is_string() ? m[key].get<std::string>() : std::string();
      };
      if (text("min") != "decr" || text("max") != "incr") {
        throw_in_file(file, fmt::format("modifier \"{}\": expected \"min\": \"decr\" and \"max\": \"incr\"", target));
      }
      std::string name = target.substr(prefix.size());
      if (name.empty() || std::find(names.begin(), names.end(), name) != names.end()) {
        throw_in_file(file, fmt::format("modifier \"{}\" is empty or repeated", target));
      }
      names.push_back(std::move(name));
    }
  }
  if (names.empty()) throw_in_file(file, "no measure-* modifier found (expected MakeHuman's measurement modifiers)");
  return names;
}

}  // namespace makehuman_files

using namespace makehuman_files;

namespace {

fs::path target_path(const fs::path& data_dir, const std::string& name) {
  return data_dir / "targets" / (name + ".target");
}

bool blank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

struct ParsedTarget {
  std::vector<int> vertices;
  std::vector<float> deltas;  // 3 per vertex
};

// A target file: "index dx dy dz" per line, '#' comments, blank lines.
ParsedTarget parse_target(std::string_view text, const fs::path& file, int vertex_count) {
  ParsedTarget t;
  t.vertices.reserve(text.size() / 20);
  t.deltas.reserve(text.size() / 20 * 3);
  std::size_t pos = 0, line = 0;
  std::vector<char> seen(static_cast<std::size_t>(vertex_count), 0);
  while (pos < text.size()) {
    ++line;
    const std::size_t nl = text.find('\n', pos);
    const std::size_t end = nl == std::string_view::npos ? text.size() : nl;
    const char* p = text.data() + pos;
    const char* e = text.data() + end;
    pos = end + 1;
    while (p < e && blank(*p)) ++p;
    if (p == e || *p == '#') continue;
    int index = 0;
    auto r = std::from_chars(p, e, index);
    if (r.ec != std::errc() || (r.ptr < e && !blank(*r.ptr))) {
      throw_at_line(file, line, "expected a vertex index (an integer) at the start of the line");
    }
    if (index < 0 || index >= vertex_count) {
      throw_at_line(
          file, line,
          fmt::format("vertex index {} is out of range (the base mesh has {} vertices)", index, vertex_count));
    }
    if (seen[static_cast<std::size_t>(index)]) {
      throw_at_line(file, line, fmt::format("vertex {} is listed twice (expected each vertex at most once)", index));
    }
    seen[static_cast<std::size_t>(index)] = 1;
    p = r.ptr;
    float d[3];
    for (float& x : d) {
      while (p < e && blank(*p)) ++p;
      const char* start = p;
      while (p < e && !blank(*p)) ++p;
      if (start == p) throw_at_line(file, line, "expected \"index dx dy dz\" (three offsets after the index)");
      const auto rr = std::from_chars(start, p, x);
      if (rr.ec != std::errc() || rr.ptr != p) {
        const auto parsed = parse_double(std::string_view(start, static_cast<std::size_t>(p - start)));
        if (!parsed) throw_at_line(file, line, "expected a number (a vertex offset in dm)");
        x = static_cast<float>(*parsed);
      }
      if (!std::isfinite(x)) throw_at_line(file, line, "the vertex offset is not finite");
    }
    while (p < e && blank(*p)) ++p;
    if (p < e && *p != '#') throw_at_line(file, line, "unexpected text after \"index dx dy dz\"");
    t.vertices.push_back(index);
    t.deltas.insert(t.deltas.end(), d, d + 3);
  }
  return t;
}

template <typename Json>
Json parse_json(const std::string& bytes, const fs::path& file, const char* what) {
  try {
    return Json::parse(bytes);
  } catch (const nlohmann::json::exception& e) {
    throw_in_file(file, fmt::format("not valid JSON ({}); expected {}", e.what(), what));
  }
}

void read_skeleton(MakeHumanAssets& a, const fs::path& file) {
  const auto j =
      parse_json<nlohmann::ordered_json>(read_asset(file, "skeleton (default.mhskel)"), file, "a MakeHuman skeleton");
  const auto N = static_cast<int>(a.base_vertices.rows());
  if (!j.is_object() || !j.contains("joints") || !j["joints"].is_object() || !j.contains("bones") ||
      !j["bones"].is_object()) {
    throw_in_file(file, "expected a JSON object with \"bones\" and \"joints\" objects");
  }
  std::unordered_map<std::string, int> joint_of;
  for (const auto& [name, list] : j["joints"].items()) {
    if (!list.is_array() || list.empty()) {
      throw_in_file(file, fmt::format("joint \"{}\": expected a non-empty list of vertex indices", name));
    }
    for (const auto& v : list) {
      if (!v.is_number_integer() || v.get<long long>() < 0 || v.get<long long>() >= N) {
        throw_in_file(file, fmt::format("joint \"{}\": expected vertex indices in 0..{}", name, N - 1));
      }
      a.joint_vertices.push_back(v.get<int>());
    }
    joint_of[name] = static_cast<int>(a.joint_names.size());
    a.joint_names.push_back(name);
    a.joint_offsets.push_back(static_cast<int>(a.joint_vertices.size()));
  }
  const auto joint = [&](const std::string& bone, const nlohmann::ordered_json& v, const char* key) {
    if (!v.is_string() || !joint_of.count(v.get<std::string>())) {
      throw_in_file(file, fmt::format("bone \"{}\": \"{}\" must name a joint of \"joints\"", bone, key));
    }
    return joint_of.at(v.get<std::string>());
  };
  struct Raw {
    std::string name, parent;
    MakeHumanBone bone;
  };
  std::vector<Raw> raw;
  std::unordered_map<std::string, int> raw_of;
  const nlohmann::ordered_json planes =
      j.contains("planes") && j["planes"].is_object() ? j["planes"] : nlohmann::ordered_json::object();
  for (const auto& [name, b] : j["bones"].items()) {
    if (!b.is_object() || !b.contains("head") || !b.contains("tail")) {
      throw_in_file(file, fmt::format("bone \"{}\": expected an object with \"head\", \"tail\" and \"parent\"", name));
    }
    Raw r;
    r.name = name;
    r.bone.name = name;
    r.bone.head_joint = joint(name, b["head"], "head");
    r.bone.tail_joint = joint(name, b["tail"], "tail");
    if (b.contains("parent") && !b["parent"].is_null()) {
      if (!b["parent"].is_string())
        throw_in_file(file, fmt::format("bone \"{}\": \"parent\" must be a bone name or null", name));
      r.parent = b["parent"].get<std::string>();
    }
    if (b.contains("rotation_plane") && b["rotation_plane"].is_string()) {
      const std::string plane = b["rotation_plane"].get<std::string>();
      if (!planes.contains(plane)) {
        throw_in_file(file, fmt::format("bone \"{}\": rotation plane \"{}\" is not in \"planes\"", name, plane));
      }
      const auto& pj = planes[plane];
      if (!pj.is_array() || pj.size() != 3) {
        throw_in_file(file, fmt::format("plane \"{}\": expected three joint names", plane));
      }
      for (int k = 0; k < 3; ++k)
        r.bone.plane_joints[static_cast<std::size_t>(k)] =
            joint(name, pj[static_cast<std::size_t>(k)], "rotation_plane");
    }
    raw_of[name] = static_cast<int>(raw.size());
    raw.push_back(std::move(r));
  }
  // Depth-first from the roots, children in file order: parents come before children.
  std::vector<std::vector<int>> children(raw.size());
  std::vector<int> roots;
  for (std::size_t i = 0; i < raw.size(); ++i) {
    if (raw[i].parent.empty()) {
      roots.push_back(static_cast<int>(i));
    } else if (!raw_of.count(raw[i].parent)) {
      throw_in_file(file, fmt::format("bone \"{}\": parent \"{}\" is not a bone", raw[i].name, raw[i].parent));
    } else {
      children[static_cast<std::size_t>(raw_of[raw[i].parent])].push_back(static_cast<int>(i));
    }
  }
  std::vector<int> new_index(raw.size(), -1);
  std::vector<std::pair<int, int>> stack;  // (raw bone, parent's new index)
  for (auto it = roots.rbegin(); it != roots.rend(); ++it) stack.emplace_back(*it, -1);
  while (!stack.empty()) {
    const auto [r, parent] = stack.back();
    stack.pop_back();
    new_index[static_cast<std::size_t>(r)] = static_cast<int>(a.bones.size());
    MakeHumanBone bone = raw[static_cast<std::size_t>(r)].bone;
    bone.parent = parent;
    a.bones.push_back(std::move(bone));
    const auto& c = children[static_cast<std::size_t>(r)];
    for (auto it = c.rbegin(); it != c.rend(); ++it) stack.emplace_back(*it, new_index[static_cast<std::size_t>(r)]);
  }
  if (a.bones.size() != raw.size()) throw_in_file(file, "the bones' parents form a cycle (expected a tree)");
}

void read_weights(MakeHumanAssets& a, const fs::path& file) {
  const auto j = parse_json<nlohmann::json>(read_asset(file, "skin weights (default_weights.mhw)"), file,
                                            "MakeHuman skin weights");
  if (!j.is_object() || !j.contains("weights") || !j["weights"].is_object()) {
    throw_in_file(file, "expected a JSON object with a \"weights\" object (bone -> [[vertex, weight], ...])");
  }
  std::unordered_map<std::string, int> bone_of;
  for (std::size_t b = 0; b < a.bones.size(); ++b) bone_of[a.bones[b].name] = static_cast<int>(b);
  std::vector<int> body_of(static_cast<std::size_t>(a.base_vertices.rows()), -1);
  for (std::size_t i = 0; i < a.body_vertices.size(); ++i)
    body_of[static_cast<std::size_t>(a.body_vertices[i])] = static_cast<int>(i);
  std::vector<Influence> influences;
  for (const auto& [bone, list] : j["weights"].items()) {
    const auto it = bone_of.find(bone);
    if (it == bone_of.end())
      throw_in_file(file, fmt::format("weights for \"{}\", which is not a bone of the skeleton", bone));
    if (!list.is_array())
      throw_in_file(file, fmt::format("bone \"{}\": expected a list of [vertex, weight] pairs", bone));
    for (const auto& pair : list) {
      if (!pair.is_array() || pair.size() != 2 || !pair[0].is_number_integer() || !pair[1].is_number()) {
        throw_in_file(file, fmt::format("bone \"{}\": expected [vertex, weight] pairs", bone));
      }
      const long long v = pair[0].get<long long>();
      if (v < 0 || v >= a.base_vertices.rows()) {
        throw_in_file(file, fmt::format("bone \"{}\": vertex {} is out of range (the base mesh has {} vertices)", bone,
                                        v, a.base_vertices.rows()));
      }
      const int body = body_of[static_cast<std::size_t>(v)];
      if (body >= 0) influences.push_back({body, it->second, pair[1].get<double>()});
    }
  }
  a.weights = build_skin_weights(static_cast<int>(a.body_vertices.size()), std::move(influences));
  int unweighted = 0, first = -1;
  for (int v = 0; v < a.weights.vertex_count(); ++v) {
    if (a.weights.influence_count(v) == 0) {
      if (first < 0) first = a.body_vertices[static_cast<std::size_t>(v)];
      ++unweighted;
    }
  }
  if (unweighted > 0) {
    throw_in_file(file, fmt::format("{} skin vertices have no weight (the first is vertex {}); expected every body "
                                    "vertex weighted",
                                    unweighted, first));
  }
}

void read_base_mesh(MakeHumanAssets& a, const fs::path& file) {
  require_asset(file, "base mesh (base.obj)");
  const io::ObjMesh obj = io::read_obj(file);
  a.base_vertices = obj.positions;
  const auto g = std::find(obj.group_names.begin(), obj.group_names.end(), "body");
  if (g == obj.group_names.end()) throw_in_file(file, "no group \"body\" (expected MakeHuman's hm08 base mesh)");
  const int body_group = static_cast<int>(g - obj.group_names.begin());
  std::vector<int> used(static_cast<std::size_t>(obj.positions.rows()), 0);
  std::vector<std::array<int, 3>> tris;
  const auto dist2 = [&](int i, int j) { return (obj.positions.row(i) - obj.positions.row(j)).squaredNorm(); };
  for (int f = 0; f < obj.face_count(); ++f) {
    if (obj.face_groups[static_cast<std::size_t>(f)] != body_group) continue;
    const int* c = obj.face_vertices.data() + obj.face_offsets[static_cast<std::size_t>(f)];
    if (obj.face_size(f) == 3) {
      tris.push_back({c[0], c[1], c[2]});
    } else if (obj.face_size(f) == 4) {
      if (dist2(c[0], c[2]) <= dist2(c[1], c[3])) {
        tris.push_back({c[0], c[1], c[2]});
        tris.push_back({c[0], c[2], c[3]});
      } else {
        tris.push_back({c[0], c[1], c[3]});
        tris.push_back({c[1], c[2], c[3]});
      }
    } else {
      throw_in_file(file, fmt::format("face {} of group \"body\" has {} corners (expected triangles and quads)", f + 1,
                                      obj.face_size(f)));
    }
    for (int k = 0; k < obj.face_size(f); ++k) used[static_cast<std::size_t>(c[k])] = 1;
  }
  std::vector<int> body_of(used.size(), -1);
  for (std::size_t v = 0; v < used.size(); ++v) {
    if (used[v]) {
      body_of[v] = static_cast<int>(a.body_vertices.size());
      a.body_vertices.push_back(static_cast<int>(v));
    }
  }
  a.body_triangles.resize(static_cast<Eigen::Index>(tris.size()), 3);
  for (std::size_t t = 0; t < tris.size(); ++t) {
    for (int k = 0; k < 3; ++k)
      a.body_triangles(static_cast<Eigen::Index>(t), k) =
          body_of[static_cast<std::size_t>(tris[t][static_cast<std::size_t>(k)])];
  }
  MatrixX3dR body(static_cast<Eigen::Index>(a.body_vertices.size()), 3);
  for (std::size_t i = 0; i < a.body_vertices.size(); ++i)
    body.row(static_cast<Eigen::Index>(i)) = a.base_vertices.row(a.body_vertices[i]);
  require_closed_outward(body, a.body_triangles, file);
}

}  // namespace

MakeHumanAssets load_makehuman_assets(const fs::path& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) {
    throw_in_file(dir, "is not a folder (expected MakeHuman's data folder, .../makehuman/makehuman/data)");
  }
  MakeHumanAssets a;
  const fs::path modifiers = dir / kMeasureModifiers;
  a.measure_names =
      parse_measure_modifiers(read_asset(modifiers, "measure modifiers (measurement_modifiers.json)"), modifiers);
  // Every file must be there before the slow part starts.
  for (const auto& s : source_files(a.measure_names)) {
    if (!fs::is_regular_file(dir / s.relative, ec)) missing(dir / s.relative, s.what);
  }
  read_base_mesh(a, dir / kBaseObj);
  read_skeleton(a, dir / kSkeleton);
  read_weights(a, dir / kWeights);
  const auto N = static_cast<int>(a.base_vertices.rows());
  std::vector<ParsedTarget> parsed;
  std::size_t entries = 0;
  for (auto& spec : target_specs(a.measure_names)) {
    const fs::path file = target_path(dir, spec.name);
    parsed.push_back(parse_target(io::read_file_bytes(file), file, N));
    entries += parsed.back().vertices.size();
    ShapeTarget t;
    t.name = std::move(spec.name);
    t.factors = spec.factors;
    a.targets.push_back(std::move(t));
  }
  reserve_huge(a.target_vertices, entries);
  reserve_huge(a.target_deltas, 3 * entries);
  for (std::size_t i = 0; i < parsed.size(); ++i) {
    a.targets[i].first = a.target_vertices.size();
    a.targets[i].count = parsed[i].vertices.size();
    a.target_vertices.insert(a.target_vertices.end(), parsed[i].vertices.begin(), parsed[i].vertices.end());
    a.target_deltas.insert(a.target_deltas.end(), parsed[i].deltas.begin(), parsed[i].deltas.end());
    parsed[i] = ParsedTarget{};
  }
  return a;
}

}  // namespace osimskin::body
