// The compiled cache of the MakeHuman assets: a binary file written after a text load and read
// back through a read-only mapping, rebuilt when a source file changes or the file is damaged.
#include "osimskin/body/makehuman.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <system_error>

#include <fmt/format.h>

#include "osimskin/body/makehuman_files.hpp"
#include "osimskin/core/atomic_file.hpp"
#include "osimskin/core/content_hash.hpp"
#include "osimskin/core/error.hpp"

namespace osimskin::body {

namespace fs = std::filesystem;
using namespace makehuman_files;

namespace {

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
  void put_vector(const std::vector<T>& v) {
    put_array(v.data(), v.size());
  }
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
  const fs::path file = cache_dir / fmt::format("makehuman-hm08-{:016x}.bin", content_hash(id, kFormatVersion));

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

}  // namespace osimskin::body
