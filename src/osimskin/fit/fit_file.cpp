#include "osimskin/fit/fit_file.hpp"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <fmt/format.h>

#include "osimskin/core/atomic_file.hpp"
#include "osimskin/core/content_hash.hpp"
#include "osimskin/core/error.hpp"
#include "osimskin/core/input_file.hpp"

namespace osimskin::fit {

namespace {

using nlohmann::json;

constexpr char kFitMagic[8] = {'O', 'S', 'K', 'F', 'I', 'T', '0', '1'};
constexpr std::size_t kPreamble = sizeof kFitMagic + sizeof(std::uint64_t);  // magic and the header's length
// Bytes per vertex (3 doubles, 4 int32 body indices, 4 float weights) and per triangle (3 int32).
constexpr std::uint64_t kVertexBytes = 3 * sizeof(double) + 4 * sizeof(std::int32_t) + 4 * sizeof(float);
constexpr std::uint64_t kTriangleBytes = 3 * sizeof(std::int32_t);

template <typename Matrix>
void write_matrix(std::ostream& out, const Matrix& m) {
  out.write(reinterpret_cast<const char*>(m.data()),
            static_cast<std::streamsize>(sizeof(typename Matrix::Scalar) * m.size()));
}

// The header's fields, each checked for its type, naming the file and the field.
class Header {
 public:
  Header(const std::filesystem::path& file, const json& h) : file_(file), h_(h) {}

  [[noreturn]] void fail(const std::string& message) const { throw InputError(file_.string(), "", message); }

  const json& field(const char* key) const {
    const auto it = h_.find(key);
    if (it == h_.end())
      fail(fmt::format("the fit file's header has no \"{}\" (expected what osimskin fit writes)", key));
    return *it;
  }
  std::string text(const char* key) const {
    const json& v = field(key);
    if (!v.is_string()) fail(fmt::format("the fit file's header: \"{}\" is not a string", key));
    return v.get<std::string>();
  }
  std::uint64_t count(const char* key) const {
    const json& v = field(key);
    if (!v.is_number_unsigned())
      fail(fmt::format("the fit file's header: \"{}\" is not a count (a whole number >= 0)", key));
    return v.get<std::uint64_t>();
  }
  // Finite numbers; `size` of them unless it is -1.
  static bool finite_numbers(const json& v, std::vector<double>& out, long size = -1) {
    if (!v.is_array() || (size >= 0 && v.size() != static_cast<std::size_t>(size))) return false;
    out.clear();
    for (const json& x : v) {
      if (!x.is_number()) return false;
      out.push_back(x.get<double>());
      if (!std::isfinite(out.back())) return false;
    }
    return true;
  }

 private:
  const std::filesystem::path& file_;
  const json& h_;
};

template <typename Matrix>
void read_matrix(const std::string& bytes, std::size_t& at, Matrix& m, Eigen::Index rows) {
  m.resize(rows, Matrix::ColsAtCompileTime);
  const std::size_t n = sizeof(typename Matrix::Scalar) * static_cast<std::size_t>(m.size());
  if (n > 0) std::memcpy(m.data(), bytes.data() + at, n);
  at += n;
}

// The header field holding the XXH64 of every byte after the header, as 16 hex digits.
constexpr const char* kArraysChecksum = "arrays_xxh64";

}  // namespace

void write_fit(const std::filesystem::path& file, const FittedBody& body, const nlohmann::json& report) {
  json header;
  header["template"] = body.template_name;
  header["model"] = body.model_name;
  header["bodies"] = body.body_names;
  header["vertices"] = body.vertex_count();
  header["triangles"] = body.triangle_count();
  header["q0"] = std::vector<double>(body.q0.data(), body.q0.data() + body.q0.size());
  json bind = json::array();
  for (const auto& x : body.bind) {
    bind.push_back(std::vector<double>{x.rotation(0, 0), x.rotation(0, 1), x.rotation(0, 2), x.rotation(1, 0),
                                       x.rotation(1, 1), x.rotation(1, 2), x.rotation(2, 0), x.rotation(2, 1),
                                       x.rotation(2, 2), x.translation.x(), x.translation.y(), x.translation.z()});
  }
  header["bind"] = bind;
  header["report"] = report;
  // The arrays' checksum, so that a flipped bit that still reads as a plausible number is caught.
  ContentHasher arrays;
  arrays.add(std::as_bytes(std::span(body.rest_vertices.data(), static_cast<std::size_t>(body.rest_vertices.size()))));
  arrays.add(std::as_bytes(std::span(body.triangles.data(), static_cast<std::size_t>(body.triangles.size()))));
  arrays.add(std::as_bytes(std::span(body.weight_bodies.data(), static_cast<std::size_t>(body.weight_bodies.size()))));
  arrays.add(std::as_bytes(std::span(body.weight_values.data(), static_cast<std::size_t>(body.weight_values.size()))));
  header[kArraysChecksum] = fmt::format("{:016x}", arrays.digest());
  const std::string text = header.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  write_file_atomically(file, [&](std::ostream& out) {
    out.write(kFitMagic, sizeof kFitMagic);
    const std::uint64_t n = text.size();
    out.write(reinterpret_cast<const char*>(&n), sizeof n);
    out.write(text.data(), static_cast<std::streamsize>(n));
    write_matrix(out, body.rest_vertices);
    write_matrix(out, body.triangles);
    write_matrix(out, body.weight_bodies);
    write_matrix(out, body.weight_values);
  });
}

FittedBody read_fit(const std::filesystem::path& file) {
  return parse_fit(read_input_file(file, "an osimskin fit file (written by `osimskin fit -o FILE`)"), file);
}

FittedBody parse_fit(const std::string& bytes, const std::filesystem::path& file) {
  auto fail = [&](const std::string& message) { throw InputError(file.string(), "", message); };
  if (bytes.size() < sizeof kFitMagic || std::memcmp(bytes.data(), kFitMagic, sizeof kFitMagic) != 0) {
    if (bytes.size() >= 6 && std::memcmp(bytes.data(), kFitMagic, 6) == 0) {
      fail(fmt::format("is a fit file of another format version ({}; this osimskin reads {}): run `osimskin fit` again",
                       printable(bytes.substr(6, 2)), std::string(kFitMagic + 6, 2)));
    }
    fail("not an osimskin fit file (written by `osimskin fit -o FILE`): it does not start with OSKFIT01");
  }
  if (bytes.size() < kPreamble) fail("the fit file is truncated: it ends before its header's length");
  std::uint64_t n = 0;
  std::memcpy(&n, bytes.data() + sizeof kFitMagic, sizeof n);
  const std::uint64_t after_preamble = bytes.size() - kPreamble;
  if (n > after_preamble) {
    fail(fmt::format("the fit file is truncated or corrupt: its header is to be {} bytes long, but {} bytes follow", n,
                     after_preamble));
  }
  json h;
  try {
    h = json::parse(bytes.begin() + static_cast<std::ptrdiff_t>(kPreamble),
                    bytes.begin() + static_cast<std::ptrdiff_t>(kPreamble + n));
  } catch (const json::exception& e) {
    fail(std::string("the fit file's header is not the JSON osimskin writes: ") + e.what());
  }
  if (!h.is_object()) fail("the fit file's header is not a JSON object");
  const Header header(file, h);

  FittedBody body;
  body.template_name = header.text("template");
  body.model_name = header.text("model");
  const json& bodies = header.field("bodies");
  if (!bodies.is_array()) fail("the fit file's header: \"bodies\" is not a list of body names");
  for (const json& b : bodies) {
    if (!b.is_string()) fail("the fit file's header: \"bodies\" holds something other than a body name");
    body.body_names.push_back(b.get<std::string>());
  }
  std::vector<double> numbers;
  if (!Header::finite_numbers(header.field("q0"), numbers))
    fail("the fit file's header: \"q0\" is not a list of finite numbers");
  body.q0 = Eigen::Map<const Eigen::VectorXd>(numbers.data(), static_cast<Eigen::Index>(numbers.size()));
  const json& bind = header.field("bind");
  if (!bind.is_array() || bind.size() != body.body_names.size()) {
    fail(fmt::format("the fit file's header: \"bind\" is not one transform per body ({} bodies)",
                     body.body_names.size()));
  }
  for (const json& b : bind) {
    if (!Header::finite_numbers(b, numbers, 12)) {
      fail(fmt::format("the fit file's header: bind transform {} is not 12 finite numbers", body.bind.size()));
    }
    const auto& v = numbers;
    RigidTransform x;
    x.rotation << v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8];
    x.translation = Eigen::Vector3d(v[9], v[10], v[11]);
    body.bind.push_back(x);
  }

  // The arrays: exactly the bytes after the header (counts checked before they are multiplied).
  const std::uint64_t nv = header.count("vertices"), nt = header.count("triangles");
  const std::uint64_t left = after_preamble - n;
  if (nv > left / kVertexBytes || nt > left / kTriangleBytes || nv * kVertexBytes + nt * kTriangleBytes > left) {
    fail(
        fmt::format("the fit file is truncated: {} vertices and {} triangles need {} bytes after the header, it has {}",
                    nv, nt, nv * kVertexBytes + nt * kTriangleBytes, left));
  }
  if (nv * kVertexBytes + nt * kTriangleBytes != left) {
    fail(fmt::format("the fit file has {} bytes after its arrays ({} vertices, {} triangles): it is corrupt",
                     left - nv * kVertexBytes - nt * kTriangleBytes, nv, nt));
  }
  std::size_t at = static_cast<std::size_t>(kPreamble + n);
  // Files written before the checksum have none; their arrays are checked by value alone below.
  if (h.contains(kArraysChecksum)) {
    const json& expected = h[kArraysChecksum];
    const std::string got = fmt::format("{:016x}", content_hash(std::string_view(bytes).substr(at)));
    if (!expected.is_string() || expected.get<std::string>() != got) {
      fail(fmt::format("the fit file is corrupt: its arrays' checksum (XXH64) is {}, the header says {}", got,
                       printable(expected.dump())));
    }
  }
  read_matrix(bytes, at, body.rest_vertices, static_cast<Eigen::Index>(nv));
  read_matrix(bytes, at, body.triangles, static_cast<Eigen::Index>(nt));
  read_matrix(bytes, at, body.weight_bodies, static_cast<Eigen::Index>(nv));
  read_matrix(bytes, at, body.weight_values, static_cast<Eigen::Index>(nv));

  for (Eigen::Index v = 0; v < body.rest_vertices.rows(); ++v) {
    if (!body.rest_vertices.row(v).allFinite()) fail(fmt::format("the fit file: vertex {} is not finite", v));
  }
  for (Eigen::Index f = 0; f < body.triangles.rows(); ++f) {
    for (int k = 0; k < 3; ++k) {
      if (body.triangles(f, k) < 0 || body.triangles(f, k) >= body.rest_vertices.rows()) {
        fail(fmt::format("the fit file: triangle {} names vertex {}, out of range (0..{})", f, body.triangles(f, k),
                         body.rest_vertices.rows() - 1));
      }
    }
  }
  const auto nb = static_cast<int>(body.body_names.size());
  for (Eigen::Index v = 0; v < body.weight_bodies.rows(); ++v) {
    for (int k = 0; k < 4; ++k) {
      if (body.weight_bodies(v, k) < -1 || body.weight_bodies(v, k) >= nb) {
        fail(fmt::format("the fit file: vertex {} is weighted to body {}, out of range (-1 for none, 0..{})", v,
                         body.weight_bodies(v, k), nb - 1));
      }
      const float w = body.weight_values(v, k);
      if (!std::isfinite(w) || w < 0.0f) {
        fail(fmt::format("the fit file: vertex {} has a skin weight {} (expected a finite weight >= 0)", v, w));
      }
    }
  }
  return body;
}

void check_fit_matches_model(const FittedBody& body, const osim::Model& model, const std::filesystem::path& file) {
  bool same = body.body_names.size() == model.bodies.size() && static_cast<std::size_t>(body.q0.size()) == model.dof();
  for (std::size_t b = 0; same && b < model.bodies.size(); ++b) same = body.body_names[b] == model.bodies[b].name;
  if (!same) {
    throw InputError(file.string(), "",
                     "this fit was made for model \"" + body.model_name + "\", whose bodies differ from \"" +
                         model.name + "\"'s: run `osimskin fit` on this model");
  }
}

}  // namespace osimskin::fit
