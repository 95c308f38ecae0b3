// MakeHuman hm08 assets: text readers, the compiled cache, target weights, instantiation and
// the shape Jacobian. Formats: base.obj (Wavefront, read by io::read_obj), default.mhskel and
// default_weights.mhw (JSON), *.target (text lines "index dx dy dz", '#' comments).
#include "osimskin/body/makehuman.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <system_error>
#include <unordered_map>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "osimskin/core/atomic_file.hpp"
#include "osimskin/core/content_hash.hpp"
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

namespace {

// ---- The asset list -------------------------------------------------------------------------

constexpr const char* kBaseObj = "3dobjs/base.obj";
constexpr const char* kSkeleton = "rigs/default.mhskel";
constexpr const char* kWeights = "rigs/default_weights.mhw";
constexpr const char* kMeasureModifiers = "modifiers/measurement_modifiers.json";

constexpr std::array<const char*, 2> kGenders{"female", "male"};
constexpr std::array<const char*, 2> kAges{"young", "old"};
constexpr std::array<const char*, 3> kLevels{"min", "average", "max"};
constexpr std::array<const char*, 2> kHeights{"min", "max"};
constexpr std::array<const char*, 2> kProportions{"uncommon", "ideal"};
constexpr std::array<const char*, 3> kEthnic{"african", "asian", "caucasian"};

struct TargetSpec {
  std::string name;  // under targets/, no extension
  TargetFactors factors;
};

// Every target the shape space uses, in the order of MakeHumanAssets::targets.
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

fs::path target_path(const fs::path& data_dir, const std::string& name) {
  return data_dir / "targets" / (name + ".target");
}

[[noreturn]] void missing(const fs::path& file, const char* what) {
  throw_in_file(file, fmt::format("missing: expected the MakeHuman asset {} here (is this a complete "
                                  "makehuman/makehuman/data folder?)",
                                  what));
}

void require_asset(const fs::path& file, const char* what) {
  std::error_code ec;
  if (!fs::exists(file, ec)) missing(file, what);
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
      throw_at_line(file, line, fmt::format("vertex index {} is out of range (the base mesh has {} vertices)", index,
                                            vertex_count));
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
  const auto j = parse_json<nlohmann::ordered_json>(read_asset(file, "skeleton (default.mhskel)"), file,
                                                    "a MakeHuman skeleton");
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
  const nlohmann::ordered_json planes = j.contains("planes") && j["planes"].is_object() ? j["planes"] : nlohmann::ordered_json::object();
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
      if (!b["parent"].is_string()) throw_in_file(file, fmt::format("bone \"{}\": \"parent\" must be a bone name or null", name));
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
      for (int k = 0; k < 3; ++k) r.bone.plane_joints[static_cast<std::size_t>(k)] = joint(name, pj[static_cast<std::size_t>(k)], "rotation_plane");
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
  for (std::size_t i = 0; i < a.body_vertices.size(); ++i) body_of[static_cast<std::size_t>(a.body_vertices[i])] = static_cast<int>(i);
  std::vector<Influence> influences;
  for (const auto& [bone, list] : j["weights"].items()) {
    const auto it = bone_of.find(bone);
    if (it == bone_of.end()) throw_in_file(file, fmt::format("weights for \"{}\", which is not a bone of the skeleton", bone));
    if (!list.is_array()) throw_in_file(file, fmt::format("bone \"{}\": expected a list of [vertex, weight] pairs", bone));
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
    for (int k = 0; k < 3; ++k) a.body_triangles(static_cast<Eigen::Index>(t), k) = body_of[static_cast<std::size_t>(tris[t][static_cast<std::size_t>(k)])];
  }
  io::MatrixX3dR body(static_cast<Eigen::Index>(a.body_vertices.size()), 3);
  for (std::size_t i = 0; i < a.body_vertices.size(); ++i) body.row(static_cast<Eigen::Index>(i)) = a.base_vertices.row(a.body_vertices[i]);
  require_closed_outward(body, a.body_triangles, file);
}

// ---- Target weights and their derivatives ---------------------------------------------------

constexpr int kMacroParameters = 9;  // gender age muscle weight height proportions african asian caucasian
enum Param { pGender = 0, pAge, pMuscle, pWeight, pHeight, pProportions, pAfrican, pAsian, pCaucasian };

struct Factor {
  double value;
  double derivative;  // d value / d parameter (mean of the one-sided ones at a kink)
};

// max(0, 2v - 1) and max(0, 1 - 2v) with their derivatives.
Factor upper(double v) { return {std::max(0.0, 2 * v - 1), v > 0.5 ? 2.0 : v < 0.5 ? 0.0 : 1.0}; }
Factor lower(double v) { return {std::max(0.0, 1 - 2 * v), v < 0.5 ? -2.0 : v > 0.5 ? 0.0 : -1.0}; }
Factor level(double v, int which) {  // 0 min, 1 average, 2 max
  const Factor lo = lower(v), hi = upper(v);
  if (which == 0) return lo;
  if (which == 2) return hi;
  return {1.0 - lo.value - hi.value, -lo.derivative - hi.derivative};
}
Factor gender_factor(double g, int which) { return which == 1 ? Factor{g, 1.0} : Factor{1.0 - g, -1.0}; }
Factor age_factor(double a, int which) {
  // Only young and old targets exist: young = 1 below 25 years (a < 0.5).
  const Factor old = a >= 0.5 ? Factor{2 * a - 1, a > 0.5 ? 2.0 : 1.0} : Factor{0.0, 0.0};
  return which == 1 ? old : Factor{1.0 - old.value, -old.derivative};
}

void check_range(const char* name, double v, double lo, double hi) {
  if (!(v >= lo && v <= hi)) {
    throw InputError("", "", fmt::format("shape parameter {} = {} is outside [{}, {}]", name, v, lo, hi));
  }
}

std::vector<double> measure_values(const MakeHumanAssets& a, const ShapeParameters& s) {
  std::vector<double> values(a.measure_names.size(), 0.0);
  for (const auto& [name, v] : s.measures) {
    const int m = a.measure_index(name);
    if (m < 0) {
      std::string known;
      for (const auto& n : a.measure_names) known += (known.empty() ? "" : ", ") + n;
      throw InputError("", "", fmt::format("unknown measure \"{}\" (known: {})", name, known));
    }
    check_range(("measure " + name).c_str(), v, -1.0, 1.0);
    values[static_cast<std::size_t>(m)] = v;
  }
  return values;
}

void check_shape(const ShapeParameters& s) {
  check_range("gender", s.gender, 0, 1);
  check_range("age", s.age, 0, 1);
  check_range("muscle", s.muscle, 0, 1);
  check_range("weight", s.weight, 0, 1);
  check_range("height", s.height, 0, 1);
  check_range("proportions", s.proportions, 0, 1);
  check_range("african", s.african, 0, 1);
  check_range("asian", s.asian, 0, 1);
  check_range("caucasian", s.caucasian, 0, 1);
}

// The factors of one target: (parameter index, factor); measures use index 9 + m.
int target_factors(const TargetFactors& f, const ShapeParameters& s, const std::vector<double>& measures,
                   std::array<std::pair<int, Factor>, 6>& out) {
  using Kind = TargetFactors::Kind;
  int n = 0;
  if (f.kind == Kind::measure) {
    const double v = measures[static_cast<std::size_t>(f.measure)];
    const Factor x = f.direction > 0 ? Factor{std::max(0.0, v), v > 0 ? 1.0 : v < 0 ? 0.0 : 0.5}
                                     : Factor{std::max(0.0, -v), v < 0 ? -1.0 : v > 0 ? 0.0 : -0.5};
    out[static_cast<std::size_t>(n++)] = {kMacroParameters + f.measure, x};
    return n;
  }
  out[static_cast<std::size_t>(n++)] = {pGender, gender_factor(s.gender, f.gender)};
  out[static_cast<std::size_t>(n++)] = {pAge, age_factor(s.age, f.age)};
  if (f.kind == Kind::ethnic) {
    const double e[3] = {s.african, s.asian, s.caucasian};
    out[static_cast<std::size_t>(n++)] = {pAfrican + f.ethnic, Factor{e[f.ethnic], 1.0}};
    return n;
  }
  out[static_cast<std::size_t>(n++)] = {pMuscle, level(s.muscle, f.muscle)};
  out[static_cast<std::size_t>(n++)] = {pWeight, level(s.weight, f.weight)};
  if (f.kind == Kind::height) out[static_cast<std::size_t>(n++)] = {pHeight, f.height == 1 ? upper(s.height) : lower(s.height)};
  if (f.kind == Kind::proportions) {
    out[static_cast<std::size_t>(n++)] = {pProportions, f.proportions == 1 ? upper(s.proportions) : lower(s.proportions)};
  }
  return n;
}

double product(const std::array<std::pair<int, Factor>, 6>& f, int n, int skip = -1) {
  double w = 1.0;
  for (int i = 0; i < n; ++i) {
    if (i != skip) w *= f[static_cast<std::size_t>(i)].second.value;
  }
  return w;
}

void apply_target(io::MatrixX3dR& v, const MakeHumanAssets& a, const ShapeTarget& t, double w) {
  const int* idx = a.target_vertices.data() + t.first;
  const float* d = a.target_deltas.data() + 3 * t.first;
  double* out = v.data();
  for (std::size_t i = 0; i < t.count; ++i) {
    double* row = out + 3 * static_cast<std::ptrdiff_t>(idx[i]);
    row[0] += w * static_cast<double>(d[3 * i]);
    row[1] += w * static_cast<double>(d[3 * i + 1]);
    row[2] += w * static_cast<double>(d[3 * i + 2]);
  }
}

// Reserves room for n elements and asks the kernel to back the block with huge pages where it
// can (transparent huge pages in "madvise" mode): tens of MB of fresh memory then cost a few
// dozen page faults instead of thousands. A no-op where the advice is not supported.
template <typename T>
void reserve_huge(std::vector<T>& v, std::size_t n) {
  v.reserve(n);
#ifdef MADV_HUGEPAGE
  constexpr std::uintptr_t kHuge = std::uintptr_t{2} << 20;
  const auto begin = reinterpret_cast<std::uintptr_t>(v.data());
  const std::uintptr_t first = (begin + kHuge - 1) & ~(kHuge - 1);
  const std::uintptr_t last = (begin + n * sizeof(T)) & ~(kHuge - 1);
  if (last > first) ::madvise(reinterpret_cast<void*>(first), last - first, MADV_HUGEPAGE);
#endif
}

io::MatrixX3dR joint_positions(const MakeHumanAssets& a, const io::MatrixX3dR& v) {
  io::MatrixX3dR joints(static_cast<Eigen::Index>(a.joint_names.size()), 3);
  for (std::size_t j = 0; j < a.joint_names.size(); ++j) {
    Eigen::RowVector3d sum = Eigen::RowVector3d::Zero();
    const int b = a.joint_offsets[j], e = a.joint_offsets[j + 1];
    for (int k = b; k < e; ++k) sum += v.row(a.joint_vertices[static_cast<std::size_t>(k)]);
    joints.row(static_cast<Eigen::Index>(j)) = sum / static_cast<double>(e - b);
  }
  return joints;
}

Eigen::Vector3d nan3() { return Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN()); }

// ---- The compiled cache ---------------------------------------------------------------------
//
// Layout (little-endian): a 48-byte header
//   char magic[8] "osimskMH", u32 format version, u32 byte-order mark 0x01020304,
//   u64 source key (hash of every source file's path, size and modification time),
//   u64 payload size, u64 payload checksum, u64 reserved (0),
// (the key and the checksum are XXH64, core/content_hash: a few milliseconds for the 25 MB),
// then the payload: base vertices, body vertex map, triangles, joints, bones, weights, measure
// names, the target count and total entry count, then each target (name, indices, offsets);
// every array is preceded by its length (see write_payload). A target's offsets are stored as
// int16 thousandths of a decimetre when that reproduces every float bit for bit (the shared
// targets have three decimals), else as floats; vertex indices as u16 when they fit. The
// cache is read through a read-only mapping and decoded into two huge-page-advised arrays:
// the 48 MB of decoded targets dominate, and page faults dominate their cost.

constexpr char kMagic[8] = {'o', 's', 'i', 'm', 's', 'k', 'M', 'H'};
// Bump when the layout changes or when the text readers change what they produce (the
// triangulation, the bone order, the weight normalisation): old caches are then rebuilt.
constexpr std::uint32_t kFormatVersion = 2;
constexpr std::uint32_t kByteOrderMark = 0x01020304;
constexpr std::size_t kHeaderSize = 48;

class Writer {
 public:
  template <typename T>
  void put(T v) {
    static_assert(std::is_trivially_copyable_v<T>);
    out_.append(reinterpret_cast<const char*>(&v), sizeof(T));
  }
  template <typename T>
  void put_array(const T* data, std::size_t n) {
    put(static_cast<std::uint64_t>(n));
    out_.append(reinterpret_cast<const char*>(data), n * sizeof(T));
  }
  template <typename T>
  void put_vector(const std::vector<T>& v) { put_array(v.data(), v.size()); }
  void put_string(const std::string& s) { put_array(s.data(), s.size()); }
  std::string& bytes() { return out_; }

 private:
  std::string out_;
};

struct CacheCorrupt : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class Reader {
 public:
  Reader(const char* p, std::size_t n) : p_(p), end_(p + n) {}
  template <typename T>
  T get() {
    T v;
    need(sizeof(T));
    std::memcpy(&v, p_, sizeof(T));
    p_ += sizeof(T);
    return v;
  }
  std::size_t count(std::size_t element_size, std::size_t max = std::numeric_limits<std::uint32_t>::max()) {
    const auto n = get<std::uint64_t>();
    if (n > max || n > static_cast<std::uint64_t>(end_ - p_) / std::max<std::size_t>(element_size, 1)) {
      throw CacheCorrupt("array length out of range");
    }
    return static_cast<std::size_t>(n);
  }
  template <typename T>
  void get_into(T* dest, std::size_t n) {
    need(n * sizeof(T));
    std::memcpy(dest, p_, n * sizeof(T));
    p_ += n * sizeof(T);
  }
  // The next n bytes, in place.
  const char* raw(std::size_t n) {
    need(n);
    const char* p = p_;
    p_ += n;
    return p;
  }
  template <typename T>
  std::vector<T> get_vector() {
    std::vector<T> v(count(sizeof(T)));
    get_into(v.data(), v.size());
    return v;
  }
  std::string get_string() {
    std::string s(count(1, 1 << 16), '\0');
    get_into(s.data(), s.size());
    return s;
  }
  bool at_end() const { return p_ == end_; }

 private:
  void need(std::size_t n) const {
    if (static_cast<std::size_t>(end_ - p_) < n) throw CacheCorrupt("truncated");
  }
  const char* p_;
  const char* end_;
};

bool same_bits(float a, float b) { return std::bit_cast<std::uint32_t>(a) == std::bit_cast<std::uint32_t>(b); }

std::string write_payload(const MakeHumanAssets& a) {
  Writer w;
  w.put_array(a.base_vertices.data(), static_cast<std::size_t>(a.base_vertices.size()));
  w.put_vector(a.body_vertices);
  w.put_array(a.body_triangles.data(), static_cast<std::size_t>(a.body_triangles.size()));
  w.put(static_cast<std::uint64_t>(a.joint_names.size()));
  for (const auto& n : a.joint_names) w.put_string(n);
  w.put_vector(a.joint_offsets);
  w.put_vector(a.joint_vertices);
  w.put(static_cast<std::uint64_t>(a.bones.size()));
  for (const auto& b : a.bones) {
    w.put_string(b.name);
    w.put<std::int32_t>(b.parent);
    w.put<std::int32_t>(b.head_joint);
    w.put<std::int32_t>(b.tail_joint);
    for (int p : b.plane_joints) w.put<std::int32_t>(p);
  }
  w.put_vector(a.weights.offsets);
  w.put_vector(a.weights.bones);
  w.put_vector(a.weights.weights);
  w.put(static_cast<std::uint64_t>(a.measure_names.size()));
  for (const auto& n : a.measure_names) w.put_string(n);
  w.put(static_cast<std::uint64_t>(a.targets.size()));
  w.put(static_cast<std::uint64_t>(a.target_vertices.size()));
  const bool small_indices = a.base_vertices.rows() <= 65536;
  std::vector<std::uint16_t> idx16;
  std::vector<std::int16_t> milli;
  for (const auto& t : a.targets) {
    w.put_string(t.name);
    const std::span<const int> vertices = a.vertices_of(t);
    const std::span<const float> deltas = a.deltas_of(t);
    w.put<std::uint8_t>(small_indices ? 2 : 4);
    if (small_indices) {
      idx16.assign(vertices.begin(), vertices.end());
      w.put_vector(idx16);
    } else {
      w.put_array(vertices.data(), vertices.size());
    }
    milli.resize(deltas.size());
    bool exact = true;
    for (std::size_t i = 0; i < deltas.size() && exact; ++i) {
      const double q = std::nearbyint(static_cast<double>(deltas[i]) * 1000.0);
      exact = std::abs(q) <= 32767.0 && same_bits(static_cast<float>(q) / 1000.0f, deltas[i]);
      milli[i] = static_cast<std::int16_t>(exact ? q : 0.0);
    }
    w.put<std::uint8_t>(exact ? 1 : 0);
    if (exact) {
      w.put_vector(milli);
    } else {
      w.put_array(deltas.data(), deltas.size());
    }
  }
  return std::move(w.bytes());
}

void validate_cached(const MakeHumanAssets& a) {
  const auto fail = [](const char* what) { throw CacheCorrupt(what); };
  const auto N = static_cast<int>(a.base_vertices.rows());
  const auto V = static_cast<int>(a.body_vertices.size());
  for (int v : a.body_vertices) {
    if (v < 0 || v >= N) fail("body vertex");
  }
  for (Eigen::Index i = 0; i < a.body_triangles.size(); ++i) {
    if (a.body_triangles.data()[i] < 0 || a.body_triangles.data()[i] >= V) fail("triangle");
  }
  if (a.joint_offsets.size() != a.joint_names.size() + 1 || a.joint_offsets.front() != 0 ||
      static_cast<std::size_t>(a.joint_offsets.back()) != a.joint_vertices.size()) {
    fail("joint offsets");
  }
  for (std::size_t j = 0; j + 1 < a.joint_offsets.size(); ++j) {
    if (a.joint_offsets[j + 1] <= a.joint_offsets[j]) fail("joint offsets");
  }
  for (int v : a.joint_vertices) {
    if (v < 0 || v >= N) fail("joint vertex");
  }
  const auto J = static_cast<int>(a.joint_names.size());
  for (std::size_t b = 0; b < a.bones.size(); ++b) {
    const auto& bone = a.bones[b];
    if (bone.parent < -1 || bone.parent >= static_cast<int>(b)) fail("bone parent");
    if (bone.head_joint < 0 || bone.head_joint >= J || bone.tail_joint < 0 || bone.tail_joint >= J) fail("bone joint");
    for (int p : bone.plane_joints) {
      if (p < -1 || p >= J) fail("plane joint");
    }
  }
  const SkinWeights& w = a.weights;
  if (w.vertex_count() != V || w.offsets.front() != 0 || static_cast<std::size_t>(w.offsets.back()) != w.bones.size() ||
      w.bones.size() != w.weights.size()) {
    fail("weights");
  }
  for (int v = 0; v < V; ++v) {
    if (w.offsets[static_cast<std::size_t>(v) + 1] < w.offsets[static_cast<std::size_t>(v)]) fail("weight offsets");
  }
  for (int b : w.bones) {
    if (b < 0 || b >= static_cast<int>(a.bones.size())) fail("weight bone");
  }
  if (a.target_deltas.size() != 3 * a.target_vertices.size()) fail("target entries");
  std::size_t next = 0;
  for (const auto& t : a.targets) {
    if (t.first != next || t.count > a.target_vertices.size() - next) fail("target range");
    next += t.count;
  }
  if (next != a.target_vertices.size()) fail("target entries");
  for (int v : a.target_vertices) {
    if (v < 0 || v >= N) fail("target vertex");
  }
}

MakeHumanAssets read_payload(const char* data, std::size_t n) {
  Reader r(data, n);
  MakeHumanAssets a;
  const std::size_t base = r.count(sizeof(double));
  if (base % 3 != 0) throw CacheCorrupt("base vertices");
  a.base_vertices.resize(static_cast<Eigen::Index>(base / 3), 3);
  r.get_into(a.base_vertices.data(), base);
  a.body_vertices = r.get_vector<int>();
  const std::size_t tri = r.count(sizeof(int));
  if (tri % 3 != 0) throw CacheCorrupt("triangles");
  a.body_triangles.resize(static_cast<Eigen::Index>(tri / 3), 3);
  r.get_into(a.body_triangles.data(), tri);
  a.joint_names.resize(r.count(8, 1 << 20));
  for (auto& s : a.joint_names) s = r.get_string();
  a.joint_offsets = r.get_vector<int>();
  a.joint_vertices = r.get_vector<int>();
  a.bones.resize(r.count(8 + 6 * 4, 1 << 20));
  for (auto& b : a.bones) {
    b.name = r.get_string();
    b.parent = r.get<std::int32_t>();
    b.head_joint = r.get<std::int32_t>();
    b.tail_joint = r.get<std::int32_t>();
    for (int& p : b.plane_joints) p = r.get<std::int32_t>();
  }
  a.weights.offsets = r.get_vector<int>();
  a.weights.bones = r.get_vector<int>();
  a.weights.weights = r.get_vector<float>();
  a.measure_names.resize(r.count(8, 1 << 16));
  for (auto& s : a.measure_names) s = r.get_string();
  const std::vector<TargetSpec> specs = target_specs(a.measure_names);
  a.targets.resize(r.count(8, 1 << 20));
  if (a.targets.size() != specs.size()) throw CacheCorrupt("target count");
  const std::size_t entries = r.count(8, std::size_t{1} << 32);  // each entry takes at least 8 bytes
  reserve_huge(a.target_vertices, entries);
  reserve_huge(a.target_deltas, 3 * entries);
  for (std::size_t i = 0; i < a.targets.size(); ++i) {
    ShapeTarget& t = a.targets[i];
    t.name = r.get_string();
    if (t.name != specs[i].name) throw CacheCorrupt("target name");
    t.factors = specs[i].factors;
    t.first = a.target_vertices.size();
    const auto width = r.get<std::uint8_t>();
    if (width == 2) {
      t.count = r.count(2);
      if (t.count > entries - t.first) throw CacheCorrupt("target entries");
      const char* p = r.raw(2 * t.count);
      for (std::size_t k = 0; k < t.count; ++k) {
        std::uint16_t v;
        std::memcpy(&v, p + 2 * k, 2);
        a.target_vertices.push_back(v);
      }
    } else if (width == 4) {
      t.count = r.count(4);
      if (t.count > entries - t.first) throw CacheCorrupt("target entries");
      const char* p = r.raw(4 * t.count);
      a.target_vertices.resize(t.first + t.count);
      std::memcpy(a.target_vertices.data() + t.first, p, 4 * t.count);
    } else {
      throw CacheCorrupt("index width");
    }
    const auto encoding = r.get<std::uint8_t>();
    const std::size_t values = r.count(encoding == 1 ? 2 : 4);
    if (values != 3 * t.count) throw CacheCorrupt("target deltas");
    const std::size_t d0 = a.target_deltas.size();
    a.target_deltas.resize(d0 + values);
    float* out = a.target_deltas.data() + d0;
    if (encoding == 1) {
      const char* p = r.raw(2 * values);
      for (std::size_t k = 0; k < values; ++k) {
        std::int16_t q;
        std::memcpy(&q, p + 2 * k, 2);
        out[k] = static_cast<float>(q) / 1000.0f;
      }
    } else if (encoding == 0) {
      std::memcpy(out, r.raw(4 * values), 4 * values);
    } else {
      throw CacheCorrupt("delta encoding");
    }
  }
  if (!r.at_end()) throw CacheCorrupt("trailing bytes");
  validate_cached(a);
  return a;
}

struct Source {
  std::string relative;  // to the data folder, '/'-separated
  const char* what;
};

std::vector<Source> source_files(const std::vector<std::string>& measure_names) {
  std::vector<Source> out{{kBaseObj, "base mesh (base.obj)"},
                          {kSkeleton, "skeleton (default.mhskel)"},
                          {kWeights, "skin weights (default_weights.mhw)"},
                          {kMeasureModifiers, "measure modifiers (measurement_modifiers.json)"}};
  for (const auto& spec : target_specs(measure_names)) out.push_back({"targets/" + spec.name + ".target", "shape target"});
  return out;
}

// Hash of every source's path (relative to the data folder), size and modification time.
std::uint64_t source_key(const fs::path& dir, const std::vector<Source>& sources) {
  Writer w;
  w.put(kFormatVersion);
  for (const auto& s : sources) {
    const fs::path file = dir / s.relative;
    struct stat st {};
    if (::stat(file.c_str(), &st) != 0 || !S_ISREG(st.st_mode)) missing(file, s.what);
    w.put_string(s.relative);
    w.put(static_cast<std::uint64_t>(st.st_size));
    w.put(static_cast<std::int64_t>(st.st_mtim.tv_sec));
    w.put(static_cast<std::int64_t>(st.st_mtim.tv_nsec));
  }
  return content_hash(w.bytes());
}

// The whole file, mapped read-only (no copy: the pages of the page cache are mapped in one go);
// `ok` is false if it cannot be opened or mapped.
class MappedFile {
 public:
  explicit MappedFile(const fs::path& file) {
    const int fd = ::open(file.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) return;
    struct stat st {};
    if (::fstat(fd, &st) == 0 && S_ISREG(st.st_mode) && st.st_size > 0) {
      void* p = ::mmap(nullptr, static_cast<std::size_t>(st.st_size), PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd, 0);
      if (p != MAP_FAILED) {
        data_ = static_cast<const char*>(p);
        size_ = static_cast<std::size_t>(st.st_size);
      }
    } else if (::fstat(fd, &st) == 0 && S_ISREG(st.st_mode)) {
      empty_ = true;
    }
    ::close(fd);
  }
  ~MappedFile() {
    if (data_) ::munmap(const_cast<char*>(data_), size_);
  }
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;
  bool ok() const { return data_ != nullptr || empty_; }
  const char* data() const { return data_; }
  std::size_t size() const { return size_; }

 private:
  const char* data_ = nullptr;
  std::size_t size_ = 0;
  bool empty_ = false;
};

enum class CacheState { ok, absent, stale, corrupt };

CacheState read_cache(const fs::path& file, std::uint64_t key, MakeHumanAssets& out) {
  std::error_code ec;
  if (!fs::exists(file, ec)) return CacheState::absent;
  // A file truncated while mapped would fault (SIGBUS) on access; the cache is only ever
  // replaced by rename, which leaves the mapped file intact.
  const MappedFile bytes(file);
  if (!bytes.ok() || bytes.size() < kHeaderSize) return CacheState::corrupt;
  Reader h(bytes.data(), kHeaderSize);
  char magic[8];
  h.get_into(magic, 8);
  if (std::memcmp(magic, kMagic, 8) != 0) return CacheState::corrupt;
  if (h.get<std::uint32_t>() != kFormatVersion || h.get<std::uint32_t>() != kByteOrderMark) return CacheState::corrupt;
  if (h.get<std::uint64_t>() != key) return CacheState::stale;
  const auto size = h.get<std::uint64_t>();
  const auto checksum = h.get<std::uint64_t>();
  if (size != bytes.size() - kHeaderSize) return CacheState::corrupt;
  const char* payload = bytes.data() + kHeaderSize;
  if (content_hash(std::string_view(payload, static_cast<std::size_t>(size))) != checksum) return CacheState::corrupt;
  try {
    out = read_payload(payload, static_cast<std::size_t>(size));
  } catch (const CacheCorrupt&) {
    return CacheState::corrupt;
  } catch (const std::bad_alloc&) {
    return CacheState::corrupt;
  }
  return CacheState::ok;
}

void write_cache(const fs::path& file, std::uint64_t key, const MakeHumanAssets& a) {
  const std::string payload = write_payload(a);
  Writer h;
  h.bytes().append(kMagic, 8);
  h.put(kFormatVersion);
  h.put(kByteOrderMark);
  h.put(key);
  h.put(static_cast<std::uint64_t>(payload.size()));
  h.put(content_hash(payload));
  h.put(std::uint64_t{0});
  write_file_atomically(file, [&](std::ostream& os) {
    os.write(h.bytes().data(), static_cast<std::streamsize>(h.bytes().size()));
    os.write(payload.data(), static_cast<std::streamsize>(payload.size()));
  });
}

}  // namespace

// ---- Public entry points ----------------------------------------------------------------------

MakeHumanAssets load_makehuman_assets(const fs::path& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) {
    throw_in_file(dir, "is not a folder (expected MakeHuman's data folder, .../makehuman/makehuman/data)");
  }
  MakeHumanAssets a;
  const fs::path modifiers = dir / kMeasureModifiers;
  a.measure_names = parse_measure_modifiers(read_asset(modifiers, "measure modifiers (measurement_modifiers.json)"), modifiers);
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

fs::path default_cache_dir() {
  if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg && *xdg && fs::path(xdg).is_absolute()) {
    return fs::path(xdg) / "osimskin";
  }
  if (const char* home = std::getenv("HOME"); home && *home) return fs::path(home) / ".cache" / "osimskin";
  return fs::temp_directory_path() / "osimskin-cache";
}

MakeHumanAssets load_makehuman_cached(const fs::path& dir, const fs::path& cache_dir, CacheReport* report) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) {
    throw_in_file(dir, "is not a folder (expected MakeHuman's data folder, .../makehuman/makehuman/data)");
  }
  const fs::path modifiers = dir / kMeasureModifiers;
  const auto measure_names =
      parse_measure_modifiers(read_asset(modifiers, "measure modifiers (measurement_modifiers.json)"), modifiers);
  const std::uint64_t key = source_key(dir, source_files(measure_names));
  fs::path canonical = fs::weakly_canonical(fs::absolute(dir), ec);
  if (ec) canonical = fs::absolute(dir);
  const std::string id = canonical.generic_string();
  const fs::path file =
      cache_dir / fmt::format("makehuman-hm08-{:016x}.bin", content_hash(id, kFormatVersion));

  CacheReport local;
  CacheReport& r = report ? *report : local;
  r = CacheReport{};
  r.file = file;
  MakeHumanAssets a;
  const CacheState state = read_cache(file, key, a);
  if (state == CacheState::ok && a.measure_names == measure_names) {
    r.outcome = CacheReport::Outcome::hit;
    return a;
  }
  r.outcome = state == CacheState::absent  ? CacheReport::Outcome::built
              : state == CacheState::stale ? CacheReport::Outcome::rebuilt_stale
                                           : CacheReport::Outcome::rebuilt_corrupt;
  a = load_makehuman_assets(dir);
  try {
    fs::create_directories(cache_dir);
    write_cache(file, key, a);
  } catch (const InputError& e) {
    r.warning = fmt::format("could not write the template cache: {}", e.what());
  } catch (const fs::filesystem_error& e) {
    r.warning = fmt::format("could not write the template cache {}: {}", file.string(), e.what());
  }
  return a;
}

std::vector<double> target_weights(const MakeHumanAssets& a, const ShapeParameters& s) {
  check_shape(s);
  const std::vector<double> measures = measure_values(a, s);
  std::vector<double> w(a.targets.size(), 0.0);
  std::array<std::pair<int, Factor>, 6> f;
  for (std::size_t t = 0; t < a.targets.size(); ++t) {
    const int n = target_factors(a.targets[t].factors, s, measures, f);
    w[t] = product(f, n);
  }
  return w;
}

io::MatrixX3dR shaped_vertices(const MakeHumanAssets& a, const ShapeParameters& s) {
  const std::vector<double> w = target_weights(a, s);
  io::MatrixX3dR v = a.base_vertices;
  for (std::size_t t = 0; t < a.targets.size(); ++t) {
    if (w[t] != 0.0) apply_target(v, a, a.targets[t], w[t]);
  }
  return v;
}

BodyTemplate instantiate(const MakeHumanAssets& a, const ShapeParameters& s) {
  const io::MatrixX3dR v = shaped_vertices(a, s);
  const io::MatrixX3dR joints_mh = joint_positions(a, v);
  BodyTemplate t;
  t.name = "makehuman";
  t.notes = "MakeHuman hm08 base mesh (CC0) with the default skeleton and skin weights";
  t.vertices.resize(static_cast<Eigen::Index>(a.body_vertices.size()), 3);
  for (std::size_t i = 0; i < a.body_vertices.size(); ++i) {
    t.vertices.row(static_cast<Eigen::Index>(i)) = makehuman_to_opensim(v.row(a.body_vertices[i]).transpose()).transpose();
  }
  t.triangles = a.body_triangles;
  std::vector<Eigen::Vector3d> joints(a.joint_names.size());
  t.joints.reserve(a.joint_names.size());
  for (std::size_t j = 0; j < a.joint_names.size(); ++j) {
    joints[j] = makehuman_to_opensim(joints_mh.row(static_cast<Eigen::Index>(j)).transpose());
    t.joints.emplace_back(a.joint_names[j], joints[j]);
  }
  t.bones.reserve(a.bones.size());
  for (const MakeHumanBone& b : a.bones) {
    TemplateBone out;
    out.name = b.name;
    out.parent = b.parent;
    out.head = joints[static_cast<std::size_t>(b.head_joint)];
    out.tail = joints[static_cast<std::size_t>(b.tail_joint)];
    if (b.plane_joints[0] >= 0) {
      // MakeHuman's get_normal and getMatrix: n = (p3 - p2) x (p2 - p1) is the bone's x axis
      // (made perpendicular to the bone), z = n x y.
      const Eigen::Vector3d& p1 = joints[static_cast<std::size_t>(b.plane_joints[0])];
      const Eigen::Vector3d& p2 = joints[static_cast<std::size_t>(b.plane_joints[1])];
      const Eigen::Vector3d& p3 = joints[static_cast<std::size_t>(b.plane_joints[2])];
      const Eigen::Vector3d d1 = p2 - p1, d2 = p3 - p2;
      const Eigen::Vector3d axis = out.tail - out.head;
      const double length = axis.norm();
      if (d1.norm() > 1e-9 && d2.norm() > 1e-9 && length > 1e-9) {
        const Eigen::Vector3d n = d2.normalized().cross(d1.normalized());
        const Eigen::Vector3d z = n.cross(axis / length);
        if (n.norm() > 1e-9 && z.norm() > 1e-9) out.roll_reference = out.head + length * z.normalized();
      }
    }
    if (!out.roll_reference.allFinite()) out.roll_reference = nan3();
    t.bones.push_back(std::move(out));
  }
  t.weights = a.weights;
  return t;
}

std::vector<std::string> shape_parameter_names(const MakeHumanAssets& a) {
  std::vector<std::string> n{"gender", "age", "muscle", "weight", "height", "proportions", "african", "asian", "caucasian"};
  n.insert(n.end(), a.measure_names.begin(), a.measure_names.end());
  return n;
}

Eigen::VectorXd shape_parameter_vector(const MakeHumanAssets& a, const ShapeParameters& s) {
  const std::vector<double> m = measure_values(a, s);
  Eigen::VectorXd p(kMacroParameters + static_cast<Eigen::Index>(m.size()));
  p.head<kMacroParameters>() << s.gender, s.age, s.muscle, s.weight, s.height, s.proportions, s.african, s.asian, s.caucasian;
  for (std::size_t i = 0; i < m.size(); ++i) p(kMacroParameters + static_cast<Eigen::Index>(i)) = m[i];
  return p;
}

ShapeParameters shape_parameters_from_vector(const MakeHumanAssets& a, const Eigen::VectorXd& p) {
  const auto P = kMacroParameters + static_cast<Eigen::Index>(a.measure_names.size());
  if (p.size() != P) {
    throw std::invalid_argument(fmt::format("shape parameter vector has {} entries, expected {}", p.size(), P));
  }
  ShapeParameters s;
  s.gender = p(pGender), s.age = p(pAge), s.muscle = p(pMuscle), s.weight = p(pWeight), s.height = p(pHeight);
  s.proportions = p(pProportions), s.african = p(pAfrican), s.asian = p(pAsian), s.caucasian = p(pCaucasian);
  for (std::size_t i = 0; i < a.measure_names.size(); ++i) s.measures[a.measure_names[i]] = p(kMacroParameters + static_cast<Eigen::Index>(i));
  return s;
}

Eigen::VectorXd shape_parameter_lower_bounds(const MakeHumanAssets& a) {
  Eigen::VectorXd lo = Eigen::VectorXd::Zero(kMacroParameters + static_cast<Eigen::Index>(a.measure_names.size()));
  lo.tail(static_cast<Eigen::Index>(a.measure_names.size())).setConstant(-1.0);
  return lo;
}

Eigen::VectorXd shape_parameter_upper_bounds(const MakeHumanAssets& a) {
  return Eigen::VectorXd::Ones(kMacroParameters + static_cast<Eigen::Index>(a.measure_names.size()));
}

ShapeLinearization linearize_shape(const MakeHumanAssets& a, const ShapeParameters& s) {
  check_shape(s);
  const std::vector<double> measures = measure_values(a, s);
  const auto P = kMacroParameters + static_cast<Eigen::Index>(a.measure_names.size());
  const auto N = a.base_vertices.rows();
  // d(base vertex coordinate)/d(parameter), MakeHuman axes, dm: row-major so that one target
  // entry updates P contiguous numbers.
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> D =
      Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>::Zero(3 * N, P);
  io::MatrixX3dR v = a.base_vertices;
  std::array<std::pair<int, Factor>, 6> f;
  std::vector<std::pair<int, double>> dw;
  for (const ShapeTarget& t : a.targets) {
    const int n = target_factors(t.factors, s, measures, f);
    const double w = product(f, n);
    dw.clear();
    for (int i = 0; i < n; ++i) {
      const double d = f[static_cast<std::size_t>(i)].second.derivative * product(f, n, i);
      if (d != 0.0) dw.emplace_back(f[static_cast<std::size_t>(i)].first, d);
    }
    if (w != 0.0) apply_target(v, a, t, w);
    if (dw.empty()) continue;
    const std::span<const int> vertices = a.vertices_of(t);
    const std::span<const float> deltas = a.deltas_of(t);
    for (std::size_t k = 0; k < vertices.size(); ++k) {
      for (int axis = 0; axis < 3; ++axis) {
        const double delta = deltas[3 * k + static_cast<std::size_t>(axis)];
        double* row = D.data() + (3 * static_cast<Eigen::Index>(vertices[k]) + axis) * P;
        for (const auto& [p, d] : dw) row[p] += delta * d;
      }
    }
  }
  ShapeLinearization out;
  out.parameters = shape_parameter_names(a);
  out.at = shape_parameter_vector(a, s);
  const io::MatrixX3dR joints_mh = joint_positions(a, v);
  const auto V = static_cast<Eigen::Index>(a.body_vertices.size());
  const auto J = static_cast<Eigen::Index>(a.joint_names.size());
  out.vertices.resize(V, 3);
  out.d_vertices.resize(3 * V, P);
  out.joints.resize(J, 3);
  out.d_joints.resize(3 * J, P);
  // OpenSim (x, y, z) = 0.1 (z_mh, y_mh, -x_mh).
  const auto to_osim = [&](Eigen::MatrixXd& dest, Eigen::Index row, const Eigen::RowVectorXd& dx,
                           const Eigen::RowVectorXd& dy, const Eigen::RowVectorXd& dz) {
    dest.row(3 * row) = 0.1 * dz;
    dest.row(3 * row + 1) = 0.1 * dy;
    dest.row(3 * row + 2) = -0.1 * dx;
  };
  for (Eigen::Index i = 0; i < V; ++i) {
    const Eigen::Index b = a.body_vertices[static_cast<std::size_t>(i)];
    out.vertices.row(i) = makehuman_to_opensim(v.row(b).transpose()).transpose();
    to_osim(out.d_vertices, i, D.row(3 * b), D.row(3 * b + 1), D.row(3 * b + 2));
  }
  for (Eigen::Index j = 0; j < J; ++j) {
    out.joints.row(j) = makehuman_to_opensim(joints_mh.row(j).transpose()).transpose();
    Eigen::RowVectorXd dx = Eigen::RowVectorXd::Zero(P), dy = dx, dz = dx;
    const int begin = a.joint_offsets[static_cast<std::size_t>(j)], end = a.joint_offsets[static_cast<std::size_t>(j) + 1];
    for (int k = begin; k < end; ++k) {
      const Eigen::Index b = a.joint_vertices[static_cast<std::size_t>(k)];
      dx += D.row(3 * b);
      dy += D.row(3 * b + 1);
      dz += D.row(3 * b + 2);
    }
    const double inv = 1.0 / static_cast<double>(end - begin);
    to_osim(out.d_joints, j, dx * inv, dy * inv, dz * inv);
  }
  return out;
}

namespace {
io::MatrixX3dR predict(const io::MatrixX3dR& x0, const Eigen::MatrixXd& d, const Eigen::VectorXd& at,
                       const Eigen::VectorXd& p) {
  if (p.size() != at.size()) {
    throw std::invalid_argument(fmt::format("shape parameter vector has {} entries, expected {}", p.size(), at.size()));
  }
  const Eigen::VectorXd step = d * (p - at);
  io::MatrixX3dR out = x0;
  out += Eigen::Map<const io::MatrixX3dR>(step.data(), x0.rows(), 3);
  return out;
}
}  // namespace

io::MatrixX3dR predict_vertices(const ShapeLinearization& lin, const Eigen::VectorXd& p) {
  return predict(lin.vertices, lin.d_vertices, lin.at, p);
}

io::MatrixX3dR predict_joints(const ShapeLinearization& lin, const Eigen::VectorXd& p) {
  return predict(lin.joints, lin.d_joints, lin.at, p);
}

}  // namespace osimskin::body
