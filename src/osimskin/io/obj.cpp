// Wavefront OBJ reader. Format reference: see obj.hpp (Wavefront "Object Files (.obj)", B1).
//
// One pass over the whole buffer with std::from_chars: no iostreams, no per-line allocation
// (base.obj, 1.7 MB, reads in a few milliseconds).
#include "osimskin/io/obj.hpp"

#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <unordered_map>

#include "osimskin/core/error.hpp"
#include "osimskin/core/parse.hpp"

namespace osimskin::io {

namespace {

bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

// Splits one line (no '\n') into blank-separated words; a word starting with '#' ends it.
class Words {
 public:
  explicit Words(std::string_view line) : line_(line) {}
  std::string_view next() {
    while (pos_ < line_.size() && is_blank(line_[pos_])) ++pos_;
    if (pos_ >= line_.size() || line_[pos_] == '#') {
      pos_ = line_.size();
      return {};
    }
    const std::size_t start = pos_;
    while (pos_ < line_.size() && !is_blank(line_[pos_])) ++pos_;
    return line_.substr(start, pos_ - start);
  }
  // The remaining words joined by single spaces (group and object names).
  std::string rest() {
    std::string out;
    for (auto w = next(); !w.empty(); w = next()) {
      if (!out.empty()) out += ' ';
      out.append(w);
    }
    return out;
  }

 private:
  std::string_view line_;
  std::size_t pos_ = 0;
};

struct Parser {
  Parser(std::string_view t, const std::filesystem::path& n) : text(t), name(n) {}

  std::string_view text;
  const std::filesystem::path& name;
  std::size_t line = 0;

  std::vector<double> positions, texcoords, normals;
  ObjMesh out;
  bool any_texcoord = false, any_normal = false;
  int group = -1, object = -1;
  std::unordered_map<std::string, int> group_index, object_index;
  // The largest positive (forward-allowed) index of each kind and its line, checked at the end.
  std::int64_t max_v = 0, max_vt = 0, max_vn = 0;
  std::size_t max_v_line = 0, max_vt_line = 0, max_vn_line = 0;

  [[noreturn]] void fail(const std::string& message) const { throw_at_line(name, line, message); }

  double number(std::string_view word, const char* what) const {
    double v = 0.0;
    const auto [ptr, ec] = std::from_chars(word.data(), word.data() + word.size(), v);
    if (ec != std::errc() || ptr != word.data() + word.size()) {
      const auto parsed = parse_double(word);  // '+1', nan/inf spellings, out-of-range values
      if (!parsed)
        fail(std::string("expected a number (") + what + "), got \"" + std::string(word.substr(0, 40)) + "\"");
      v = *parsed;
    }
    if (!std::isfinite(v)) fail(std::string("the ") + what + " is not finite");
    return v;
  }

  // Reads `count` required numbers (and `optional` more, defaulting to 0) into `dest`.
  void numbers(Words& words, int required, int optional, std::vector<double>& dest, const char* what) {
    for (int i = 0; i < required + optional; ++i) {
      const auto w = words.next();
      if (w.empty()) {
        if (i < required) {
          fail("expected " + std::to_string(required) + (required == 1 ? " number" : " numbers") + " (" + what + ")");
        }
        dest.push_back(0.0);
        continue;
      }
      dest.push_back(number(w, what));
    }
  }

  // A 1-based or negative OBJ index into a list of `count` elements so far, to 0-based.
  int resolve(std::string_view word, std::size_t count, std::int64_t& max_seen, std::size_t& max_line,
              const char* what) {
    std::int64_t i = 0;
    const auto [ptr, ec] = std::from_chars(word.data(), word.data() + word.size(), i);
    if (word.empty() || ec != std::errc() || ptr != word.data() + word.size()) {
      fail(std::string("expected a ") + what + " index (an integer), got \"" + std::string(word.substr(0, 40)) + "\"");
    }
    if (i == 0) fail(std::string(what) + " index 0: OBJ indices start at 1 (or are negative, counting back)");
    if (i < 0) {
      if (-i > static_cast<std::int64_t>(count)) {
        fail(std::string("relative ") + what + " index " + std::to_string(i) + " reaches before the first one (" +
             std::to_string(count) + " defined so far)");
      }
      return static_cast<int>(static_cast<std::int64_t>(count) + i);
    }
    if (i > std::numeric_limits<int>::max()) fail(std::string(what) + " index " + std::to_string(i) + " is too large");
    if (i > max_seen) {
      max_seen = i;
      max_line = line;
    }
    return static_cast<int>(i - 1);
  }

  void face(Words& words) {
    const std::size_t first = out.face_vertices.size();
    for (auto w = words.next(); !w.empty(); w = words.next()) {
      // v, v/vt, v//vn, v/vt/vn
      const auto s1 = w.find('/');
      const auto v_part = w.substr(0, s1);
      std::string_view t_part, n_part;
      if (s1 != std::string_view::npos) {
        const auto rest = w.substr(s1 + 1);
        const auto s2 = rest.find('/');
        t_part = rest.substr(0, s2);
        if (s2 != std::string_view::npos) {
          n_part = rest.substr(s2 + 1);
          if (n_part.empty() || n_part.find('/') != std::string_view::npos) {
            fail("expected a face corner v, v/vt, v//vn or v/vt/vn, got \"" + std::string(w.substr(0, 40)) + "\"");
          }
        } else if (t_part.empty()) {
          fail("expected a face corner v, v/vt, v//vn or v/vt/vn, got \"" + std::string(w.substr(0, 40)) + "\"");
        }
      }
      out.face_vertices.push_back(resolve(v_part, positions.size() / 3, max_v, max_v_line, "vertex"));
      if (!t_part.empty()) {
        out.face_texcoords.push_back(resolve(t_part, texcoords.size() / 2, max_vt, max_vt_line, "texture coordinate"));
        any_texcoord = true;
      } else {
        out.face_texcoords.push_back(-1);
      }
      if (!n_part.empty()) {
        out.face_normals.push_back(resolve(n_part, normals.size() / 3, max_vn, max_vn_line, "normal"));
        any_normal = true;
      } else {
        out.face_normals.push_back(-1);
      }
    }
    if (out.face_vertices.size() == first) fail("a face needs at least one vertex");
    if (out.face_vertices.size() > static_cast<std::size_t>(std::numeric_limits<int>::max()))
      fail("too many face corners");
    out.face_offsets.push_back(static_cast<int>(out.face_vertices.size()));
    if (group < 0) group = intern(group_index, out.group_names, "default");
    out.face_groups.push_back(group);
    out.face_objects.push_back(object);
  }

  static int intern(std::unordered_map<std::string, int>& index, std::vector<std::string>& names, std::string n) {
    const auto [it, inserted] = index.try_emplace(n, static_cast<int>(names.size()));
    if (inserted) names.push_back(std::move(n));
    return it->second;
  }

  void statement(std::string_view text_line) {
    Words words(text_line);
    const auto keyword = words.next();
    if (keyword.empty()) return;
    if (keyword == "v") {
      numbers(words, 3, 0, positions, "vertex coordinate");
      out.vertex_objects.push_back(object);
    } else if (keyword == "vt") {
      numbers(words, 1, 1, texcoords, "texture coordinate");
    } else if (keyword == "vn") {
      numbers(words, 3, 0, normals, "normal component");
    } else if (keyword == "f" || keyword == "fo") {
      face(words);
    } else if (keyword == "g") {
      std::string n = words.rest();
      group = intern(group_index, out.group_names, n.empty() ? std::string("default") : std::move(n));
    } else if (keyword == "o") {
      object = intern(object_index, out.object_names, words.rest());
    }
    // Everything else (s, usemtl, mtllib, l, p, vp, curves) carries nothing we use.
  }

  void run() {
    std::size_t pos = 0;
    while (pos < text.size()) {
      ++line;
      const char* nl = static_cast<const char*>(std::memchr(text.data() + pos, '\n', text.size() - pos));
      const std::size_t end = nl ? static_cast<std::size_t>(nl - text.data()) : text.size();
      std::string_view l = text.substr(pos, end - pos);
      pos = end + 1;
      while (!l.empty() && is_blank(l.back())) l.remove_suffix(1);
      if (!l.empty() && l.back() == '\\' && trim(l).front() != '#') {
        fail("line continuation ('\\' at the end of a line) is not supported");
      }
      statement(l);
    }
    check(max_v, positions.size() / 3, max_v_line, "vertex", "vertices");
    check(max_vt, texcoords.size() / 2, max_vt_line, "texture coordinate", "texture coordinates");
    check(max_vn, normals.size() / 3, max_vn_line, "normal", "normals");

    out.positions = Eigen::Map<const MatrixX3dR>(positions.data(), static_cast<Eigen::Index>(positions.size() / 3), 3);
    out.texcoords = Eigen::Map<const MatrixX2dR>(texcoords.data(), static_cast<Eigen::Index>(texcoords.size() / 2), 2);
    out.normals = Eigen::Map<const MatrixX3dR>(normals.data(), static_cast<Eigen::Index>(normals.size() / 3), 3);
    if (!any_texcoord) out.face_texcoords.clear();
    if (!any_normal) out.face_normals.clear();
  }

  void check(std::int64_t max_seen, std::size_t count, std::size_t at_line, const char* what, const char* plural) {
    if (max_seen > static_cast<std::int64_t>(count)) {
      line = at_line;
      fail(std::string(what) + " index " + std::to_string(max_seen) + " is out of range: the file has " +
           std::to_string(count) + " " + plural);
    }
  }
};

}  // namespace

ObjMesh parse_obj(std::string_view text, const std::filesystem::path& name) {
  Parser p(text, name);
  p.run();
  return std::move(p.out);
}

ObjMesh read_obj(const std::filesystem::path& file) { return parse_obj(read_file_bytes(file), file); }

TriangleMesh to_triangle_mesh(const ObjMesh& obj) {
  TriangleMesh mesh;
  mesh.vertices = obj.positions;
  std::size_t count = 0;
  for (int f = 0; f < obj.face_count(); ++f) {
    if (obj.face_size(f) >= 3) count += static_cast<std::size_t>(obj.face_size(f) - 2);
  }
  mesh.triangles.resize(static_cast<Eigen::Index>(count), 3);
  const bool has_normals = !obj.face_normals.empty();
  MatrixX3dR sums = MatrixX3dR::Zero(has_normals ? obj.positions.rows() : 0, 3);
  std::vector<char> covered(has_normals ? static_cast<std::size_t>(obj.positions.rows()) : 0, 0);
  bool normals_ok = has_normals;
  Eigen::Index t = 0;
  for (int f = 0; f < obj.face_count(); ++f) {
    const int begin = obj.face_offsets[f], end = obj.face_offsets[f + 1];
    if (end - begin < 3) continue;
    for (int k = begin + 2; k < end; ++k) {
      mesh.triangles.row(t++) << obj.face_vertices[begin], obj.face_vertices[k - 1], obj.face_vertices[k];
    }
    if (normals_ok) {
      for (int k = begin; k < end; ++k) {
        const int n = obj.face_normals[k];
        if (n < 0) {
          normals_ok = false;
          break;
        }
        sums.row(obj.face_vertices[k]) += obj.normals.row(n);
        covered[obj.face_vertices[k]] = 1;
      }
    }
  }
  if (normals_ok) {
    for (Eigen::Index v = 0; v < sums.rows() && normals_ok; ++v) {
      const double len = sums.row(v).norm();
      if (!covered[v] || !(len > 0.0)) {
        normals_ok = false;
      } else {
        sums.row(v) /= len;
      }
    }
  }
  if (normals_ok) {
    mesh.normals = std::move(sums);
  } else {
    mesh.normals.resize(0, 3);
  }
  return mesh;
}

}  // namespace osimskin::io
