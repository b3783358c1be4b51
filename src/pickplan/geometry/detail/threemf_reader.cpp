// pickplan's own 3MF reader (3MF Core Specification 1.x). A 3MF file is a zip package; its
// root 3D model part (named by _rels/.rels) holds <resources> of <object>s, each a <mesh>
// (<vertices>, <triangles>) or <components> referring to other objects with a transform,
// and a <build> whose <item>s place objects. The mesh read is every build item's object,
// its components resolved recursively, transformed and concatenated. Components and items
// may name an object in another model part of the package with the production extension's
// p:path. Elements of other namespaces (materials, colours, extensions) are skipped.
//
// Every malformed input gives an InputError naming the file, the part, the line and the
// problem; nothing is guessed. A part is parsed as it inflates, a window at a time, so memory
// holds the meshes, not the XML; the package may declare at most kMaxInputFileBytes of
// inflated content, and the instanced mesh is capped before it is built.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include "pickplan/core/error.hpp"
#include "pickplan/core/input_file.hpp"
#include "pickplan/geometry/detail/readers.hpp"
#include "pickplan/geometry/detail/xml_scan.hpp"

namespace pickplan::geometry::detail {
namespace {

using xml::clip;
using xml::decode_entities;
using xml::percent_decode;
using xml::iequals;
using xml::is_space;
using xml::parse_index;
using xml::Tag;
using xml::trim;
using xml::XmlScanner;

constexpr std::string_view kCoreNs = "http://schemas.microsoft.com/3dmanufacturing/core/2015/02";
constexpr std::string_view kProductionNs =
    "http://schemas.microsoft.com/3dmanufacturing/production/2015/06";
// Required extensions that change nothing in the geometry pickplan reads.
constexpr std::string_view kHarmlessNs[] = {
    kProductionNs,  // read: p:path
    "http://schemas.microsoft.com/3dmanufacturing/material/2015/02",
    "http://schemas.microsoft.com/3dmanufacturing/trianglesets/2021/07",
};

// The instanced mesh (every item, every component) may hold at most as many triangles as the
// largest binary STL pickplan reads (kMaxInputFileBytes / 50 bytes per facet), and three
// times as many vertices.
constexpr std::uint64_t kMaxTriangles = kMaxInputFileBytes / 50;
constexpr std::uint64_t kMaxVertices = 3 * kMaxTriangles;
constexpr int kMaxDepth = 64;  // components within components

struct ThreeMfUnit {
  const char* name;
  double metres;
};
constexpr ThreeMfUnit kThreeMfUnits[] = {{"micron", 1e-6},     {"millimeter", 1e-3},
                                         {"centimeter", 1e-2}, {"inch", 0.0254},
                                         {"foot", 0.3048},     {"meter", 1.0}};

// --- numbers and transforms ----------------------------------------------------------------

enum class Num { kOk, kNotANumber, kOutOfRange };

// An ST_Number: [+-] digits [. digits] [e [+-] digits] (also "5." and ".5"), surrounding
// whitespace allowed; not inf or nan. Values below the smallest double read as 0.
Num parse_number(std::string_view s, double& v) {
  s = trim(s);
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  const char* b = s.data();
  const char* e = b + s.size();
  const char* q = (b != e && *b == '-') ? b + 1 : b;
  if (q == e || !((*q >= '0' && *q <= '9') || *q == '.')) return Num::kNotANumber;
  auto [ptr, ec] = std::from_chars(b, e, v);
  if (ptr != e) return Num::kNotANumber;
  if (ec == std::errc::result_out_of_range) {
    const auto x = s.find_first_of("eE");
    if (x != std::string_view::npos && x + 1 < s.size() && s[x + 1] == '-') {
      v = *b == '-' ? -0.0 : 0.0;
      return Num::kOk;
    }
    return Num::kOutOfRange;
  }
  return ec == std::errc() ? Num::kOk : Num::kNotANumber;
}

// p' = a p + t. 3MF writes "m00 m01 m02 m10 m11 m12 m20 m21 m22 m30 m31 m32" for the
// row-vector form [x y z 1] · M, so a(r, c) = m[3c + r] and t(r) = m[9 + r].
struct Affine {
  double a[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  double t[3] = {0, 0, 0};
  bool identity = true;

  Vec3 apply(const Vec3& p) const {
    return Vec3(a[0][0] * p.x() + a[0][1] * p.y() + a[0][2] * p.z() + t[0],
                a[1][0] * p.x() + a[1][1] * p.y() + a[1][2] * p.z() + t[1],
                a[2][0] * p.x() + a[2][1] * p.y() + a[2][2] * p.z() + t[2]);
  }
  double det() const {
    return a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) -
           a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0]) +
           a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
  }
  /// This transform applied after `inner`.
  Affine after(const Affine& inner) const {
    if (identity) return inner;
    if (inner.identity) return *this;
    Affine r;
    r.identity = false;
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) {
        r.a[i][j] = a[i][0] * inner.a[0][j] + a[i][1] * inner.a[1][j] + a[i][2] * inner.a[2][j];
      }
      r.t[i] = a[i][0] * inner.t[0] + a[i][1] * inner.t[1] + a[i][2] * inner.t[2] + t[i];
    }
    return r;
  }
};

// Empty when `s` is a valid ST_Matrix3D (then in `xf`), else what is wrong with it.
std::string parse_transform(std::string_view s, Affine& xf) {
  double m[12];
  std::size_t n = 0;
  for (std::size_t i = 0; i < s.size();) {
    while (i < s.size() && is_space(s[i])) ++i;
    const std::size_t b = i;
    while (i < s.size() && !is_space(s[i])) ++i;
    if (i == b) break;
    double v = 0;
    const std::string_view tok = s.substr(b, i - b);
    const Num r = parse_number(tok, v);
    if (r != Num::kOk) {
      return "'" + clip(tok) + "' is " +
             (r == Num::kOutOfRange ? "beyond the range of a double" : "not a number");
    }
    if (n < 12) m[n] = v;
    ++n;
  }
  if (n != 12) {
    return "has " + std::to_string(n) +
           " numbers; a 3MF transform has 12 (m00 m01 m02 m10 m11 m12 m20 m21 m22 m30 m31 m32)";
  }
  static constexpr double kIdentity[12] = {1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0};
  xf.identity = std::equal(m, m + 12, kIdentity);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) xf.a[r][c] = m[3 * c + r];
    xf.t[r] = m[9 + r];
  }
  return {};
}

// --- the model ------------------------------------------------------------------------------

// Where an object is referred to from: a build item's or a component's reference.
struct Ref {
  std::uint32_t part = 0;     // the part that defines the object (p:path, else the own part)
  std::uint64_t id = 0;       // objectid
  std::string id_text;        // as written
  Affine xf;                  // the reference's transform
  std::uint32_t in_part = 0;  // the part the reference is written in
  std::size_t line = 0;       // the line of its tag there
  std::int64_t item = -1;     // the build item's number; -1 for a component
  std::string owner;          // the id of the object a component belongs to
  std::string path;           // p:path (decoded), empty when none
  std::uint32_t target = UINT32_MAX;  // the object, once resolved
};

struct Object {
  std::uint64_t id = 0;
  std::string id_text;
  std::size_t line = 0;
  bool has_mesh = false;
  std::vector<Vec3> vertices;
  std::vector<Tri> triangles;
  std::vector<Ref> components;
  // count(): 0 not yet, 1 on the path being counted, 2 counted.
  std::uint8_t state = 0;
  std::uint64_t out_vertices = 0, out_triangles = 0;  // with its components, instanced
};

struct Part {
  std::string name;  // the zip entry, without a leading '/'
  std::vector<Object> objects;
  std::unordered_map<std::uint64_t, std::uint32_t> by_id;
};

enum class Kind : std::uint8_t {
  kOther,
  kModel,
  kResources,
  kObject,
  kMesh,
  kVertices,
  kVertex,
  kTriangles,
  kTriangle,
  kComponents,
  kComponent,
  kBuild,
  kItem
};

// The core element `name` as a child of `parent`; kOther for anything else.
Kind classify(Kind parent, std::string_view n) {
  switch (parent) {
    case Kind::kModel:
      return n == "resources" ? Kind::kResources : n == "build" ? Kind::kBuild : Kind::kOther;
    case Kind::kResources:
      return n == "object" ? Kind::kObject : Kind::kOther;
    case Kind::kObject:
      return n == "mesh" ? Kind::kMesh : n == "components" ? Kind::kComponents : Kind::kOther;
    case Kind::kMesh:
      return n == "vertices" ? Kind::kVertices : n == "triangles" ? Kind::kTriangles : Kind::kOther;
    case Kind::kVertices:
      return n == "vertex" ? Kind::kVertex : Kind::kOther;
    case Kind::kTriangles:
      return n == "triangle" ? Kind::kTriangle : Kind::kOther;
    case Kind::kComponents:
      return n == "component" ? Kind::kComponent : Kind::kOther;
    case Kind::kBuild:
      return n == "item" ? Kind::kItem : Kind::kOther;
    default:
      return Kind::kOther;
  }
}

std::uint64_t sat_add(std::uint64_t a, std::uint64_t b) {
  return a > (std::uint64_t{1} << 62) - b ? (std::uint64_t{1} << 62) : a + b;
}

// Line numbers of a text read in pieces: newlines are counted up to a position as the text
// goes by (positions asked for only grow), so each byte is counted once.
class LineCounter {
 public:
  /// The line of offset `pos` (of the whole text); `view` holds the text from offset `base`.
  std::size_t line_at(std::size_t pos, std::string_view view, std::size_t base) {
    if (pos > counted_) {
      const std::size_t from = counted_ - base;
      const std::size_t to = std::min(pos - base, view.size());
      lines_ += static_cast<std::size_t>(std::count(view.begin() + from, view.begin() + to, '\n'));
      counted_ = base + to;
    }
    return lines_;
  }

 private:
  std::size_t counted_ = 0;  // newlines before this offset are in lines_
  std::size_t lines_ = 1;
};

class Reader {
 public:
  Reader(std::span<const std::uint8_t> zip, std::string_view name, const LoadLimits& limits)
      : zip_(zip), name_(name), budget_(name_, limits) {}

  RawMesh read() {
    budget_.check();
    if (zip_.empty()) throw InputError(name_ + ": the file is empty");
    auto entries = list_zip(zip_);
    if (!entries) {
      throw InputError(name_ +
                       ": not a zip archive (a .3mf file is a zip package of XML parts): the "
                       "file is damaged or not 3MF; re-export it");
    }
    entries_ = std::move(*entries);
    check_inflated_size();
    raw_.format = "3mf";
    raw_.indexed = true;
    load_part(model_part_name(), nullptr, 0);
    Part& root = *parts_[0];
    // The other model parts that the root part's p:path attributes name, each read once.
    for (auto& o : root.objects) {
      for (auto& c : o.components) {
        if (!c.path.empty()) c.part = load_part(c.path, &root, c.line);
      }
    }
    for (auto& item : items_) {
      if (!item.path.empty()) item.part = load_part(item.path, &root, item.line);
    }
    if (!build_seen_) fail(root, 0, "the model has no <build>: it places no object; re-export it");
    if (items_.empty()) {
      fail(root, build_line_,
           "the <build> holds no <item>: the file places no object; re-export it");
    }
    std::uint64_t nv = 0, nt = 0;
    for (auto& item : items_) {
      Object& o = resolve(item);
      count(*parts_[item.part], o, 0);
      nv = sat_add(nv, o.out_vertices);
      nt = sat_add(nt, o.out_triangles);
    }
    if (nt > kMaxTriangles || nv > kMaxVertices) {
      throw InputError(name_ + ": the build places " + std::to_string(nt) + " triangles and " +
                       std::to_string(nv) +
                       " vertices (every item and component instanced), more than the " +
                       std::to_string(kMaxTriangles) +
                       " triangles pickplan reads (as many as the largest binary STL it "
                       "reads); reduce the mesh or the number of copies");
    }
    if (items_.size() == 1 && items_[0].xf.identity) {
      Object& o = object(items_[0]);
      if (o.components.empty()) {  // the usual case: one mesh, as it is
        raw_.vertices = std::move(o.vertices);
        raw_.triangles = std::move(o.triangles);
        return finish();
      }
    }
    raw_.vertices.reserve(nv);
    raw_.triangles.reserve(nt);
    for (const auto& item : items_) emit(object(item), item.xf);
    return finish();
  }

 private:
  /// Throws the InputError `what` at `line` of `part` (0: no line).
  [[noreturn]] void fail(const Part& part, std::size_t line, const std::string& what) const {
    throw InputError(name_ + ": " + part.name +
                     (line == 0 ? std::string() : ":" + std::to_string(line)) + ": " + what);
  }

  RawMesh finish() {
    if (empty_objects_ > 0) {
      raw_.warnings.push_back(std::to_string(empty_objects_) +
                              " object(s) the build uses have neither a <mesh> nor "
                              "<components> (an extension's geometry, such as slices, is not "
                              "read): they add nothing");
    }
    if (singular_ > 0) {
      raw_.warnings.push_back(std::to_string(singular_) +
                              " transform(s) have determinant 0: they flatten their objects");
    }
    return std::move(raw_);
  }

  // assimp inflated each entry of a package into memory at the size its directory declares,
  // and pickplan reads parts at most at their declared size: refuse a package that declares
  // more than pickplan reads.
  void check_inflated_size() const {
    std::uint64_t total = 0;
    bool zip64 = false;
    for (const auto& e : entries_) {
      zip64 = zip64 || e.inflated_size == 0xFFFFFFFFu;
      total += e.inflated_size;
    }
    if (zip64 || total > kMaxInputFileBytes) {
      char gib[32];
      std::snprintf(gib, sizeof(gib), "%.3g", static_cast<double>(total) / (1 << 30));
      throw InputError(name_ + ": the 3MF package inflates to " +
                       (zip64 ? std::string("over 4 GiB (zip64)") : std::string(gib) + " GiB") +
                       ", more than the 1 GiB pickplan reads (a zip bomb?); re-export the "
                       "model, or convert it to STL");
    }
  }

  // The root model part, as _rels/.rels names it (3D/3dmodel.model when it names none).
  std::string model_part_name() const {
    const auto rels = read_zip_entry(zip_, "_rels/.rels", 1 << 20);
    if (rels) {
      XmlScanner xs(*rels);
      Tag tag;
      while (xs.next(tag)) {
        if (tag.closing || tag.name != "Relationship") continue;
        const auto type = xml::attr(tag.attrs, "Type");
        const auto target = xml::attr(tag.attrs, "Target");
        if (type && target && type->ends_with("/3dmodel")) {
          std::string t = decode_entities(*target);
          while (!t.empty() && t.front() == '/') t.erase(0, 1);
          return t;
        }
      }
    }
    return "3D/3dmodel.model";
  }

  const ZipEntryInfo* find_entry(const std::string& name) const {
    for (const auto& e : entries_) {
      if (iequals(e.name, name)) return &e;
    }
    return nullptr;
  }

  // The part `name` (a package path, with or without the leading '/'), read and parsed once;
  // `from` and `line` say who names it (nullptr: the root part, named by the package).
  std::uint32_t load_part(std::string name, const Part* from, std::size_t line) {
    while (!name.empty() && name.front() == '/') name.erase(0, 1);
    for (std::uint32_t i = 0; i < parts_.size(); ++i) {
      if (iequals(parts_[i]->name, name)) return i;
    }
    const ZipEntryInfo* e = find_entry(name);
    if (e == nullptr) e = find_entry(percent_decode(name));
    if (e == nullptr) {
      std::string models;
      for (const auto& x : entries_) {
        if (x.name.size() > 6 && iequals(x.name.substr(x.name.size() - 6), ".model")) {
          models += (models.empty() ? "" : ", ") + clip(x.name);
        }
      }
      const std::string held =
          models.empty() ? std::string("no model part at all") : "the model part(s) " + models;
      if (from == nullptr) {
        throw InputError(name_ + ": the package has no 3D model part '" + clip(name) +
                         "' (the part _rels/.rels names; the package holds " + held +
                         "): the file is damaged or not 3MF; re-export it");
      }
      fail(*from, line,
           "p:path refers to the model part '" + clip(name) +
               "', which the package does not hold (it holds " + held +
               "): the file is damaged; re-export it");
    }
    if (e->method != 0 && e->method != 8) {
      throw InputError(name_ + ": the model part " + clip(e->name) +
                       " is compressed with zip method " + std::to_string(e->method) +
                       "; 3MF packages use deflate (8) or none (0); re-export the file");
    }
    budget_.check();
    auto p = std::make_unique<Part>();
    p->name = e->name;
    const auto index = static_cast<std::uint32_t>(parts_.size());
    parts_.push_back(std::move(p));
    parse(*parts_.back(), index, *e);
    return index;
  }

  // --- parsing ------------------------------------------------------------------------------

  struct Open {
    std::string qname;
    Kind kind;
    std::uint32_t ns_mark;
    std::size_t line;
  };

  std::string_view uri_of(std::string_view prefix) const {
    for (std::size_t i = ns_.size(); i-- > 0;) {
      if (ns_[i].first == prefix) return ns_[i].second;
    }
    if (prefix == "xml") return "http://www.w3.org/XML/1998/namespace";
    return prefix.empty() ? std::string_view() : std::string_view("?undeclared");
  }
  // Core elements: the namespace of the part's <model> (3MF's core namespace, unless the
  // file misspells it), or none at all (files that declare none).
  bool is_core(std::string_view prefix) const {
    const std::string_view uri = uri_of(prefix);
    return uri == core_uri_ || uri.empty();
  }

  std::optional<std::string_view> get(std::string_view key) const {
    for (const auto& [k, v] : attrs_) {
      if (k == key) return v;
    }
    return std::nullopt;
  }
  // The production extension's p:path, decoded; empty when absent.
  std::string path_attr() const {
    for (const auto& [k, v] : attrs_) {
      const auto prefix = xml::prefix_of(k);
      if (!prefix.empty() && xml::local_of(k) == "path" && uri_of(prefix) == kProductionNs) {
        return decode_entities(v);
      }
    }
    return {};
  }

  std::string object_label(const Part& part, std::string_view id) const {
    return "object " + clip(id) + (&part == parts_[0].get() ? "" : " of " + clip(part.name));
  }

  // The line of the current tag (of the part being parsed).
  std::size_t here() { return lines_.line_at(tag_pos_, view_, view_base_); }

  void read_unit(const Part& part, bool root) {
    const auto unit = get("unit");
    if (root) {
      if (!unit) {
        raw_.unit_metres = 1e-3;
        raw_.unit_declared = "3MF without a unit attribute (millimetre by the specification)";
      } else {
        raw_.unit_declared = "3MF unit=\"" + clip(*unit) + "\"";
        raw_.unit_metres = 0;
        for (const auto& u : kThreeMfUnits) {
          if (*unit == u.name) raw_.unit_metres = u.metres;
        }
      }
      root_unit_ = std::string(unit.value_or("millimeter"));
    } else if (unit.value_or("millimeter") != root_unit_) {
      fail(part, here(),
           "the part declares unit=\"" + clip(unit.value_or("millimeter")) +
               "\" but the root model part " + clip(parts_[0]->name) + " unit=\"" +
               clip(root_unit_) +
               "\"; pickplan reads packages whose model parts share one "
               "unit: re-export the file");
    }
    const auto required = get("requiredextensions");
    if (!root || !required) return;
    for (std::size_t i = 0; i < required->size();) {
      while (i < required->size() && is_space((*required)[i])) ++i;
      const std::size_t b = i;
      while (i < required->size() && !is_space((*required)[i])) ++i;
      if (i == b) break;
      const std::string_view prefix = required->substr(b, i - b);
      const std::string_view uri = uri_of(prefix);
      if (uri.empty() || uri.front() == '?') {
        raw_.warnings.push_back("requiredextensions names the prefix '" + clip(prefix) +
                                "', which the <model> does not declare: ignored");
      } else if (std::find(std::begin(kHarmlessNs), std::end(kHarmlessNs), uri) ==
                 std::end(kHarmlessNs)) {
        raw_.warnings.push_back("the model requires the 3MF extension " + clip(uri, 200) +
                                " (requiredextensions \"" + clip(prefix) +
                                "\"), which pickplan does not read: only the core <mesh> "
                                "triangles are used, and what the extension adds is missing");
      }
    }
  }

  void read_transform(const Part& part, const std::string& what, Affine& xf) {
    const auto t = get("transform");
    if (!t) return;
    const std::string why = parse_transform(*t, xf);
    if (!why.empty()) {
      fail(
          part, here(),
          what + ": transform=\"" + clip(*t) + "\" " + why + ": the file is corrupt; re-export it");
    }
    if (!xf.identity && xf.det() == 0) ++singular_;
  }

  // An objectid attribute (and the transform and p:path beside it) into `ref`; the part a
  // p:path names is read after the root part.
  void read_ref(const Part& part, std::uint32_t index, const std::string& what, Ref& ref) {
    const auto id = get("objectid");
    const auto v = id ? parse_index(*id) : std::nullopt;
    if (!v) {
      fail(part, here(),
           what +
               (id ? " has objectid=\"" + clip(*id) + "\", not an object id"
                   : std::string(" has no objectid")) +
               ": the file is corrupt; re-export it");
    }
    ref.id = *v;
    ref.id_text = std::string(*id);
    ref.in_part = index;
    ref.line = here();
    ref.part = index;
    read_transform(part, what, ref.xf);
    ref.path = path_attr();
    if (!ref.path.empty() && index != 0) {
      fail(part, ref.line,
           what +
               " has a p:path, but the 3MF production extension allows references to other "
               "model parts only from the root model part: the file is corrupt; re-export it");
    }
  }

  // Parses the part's text as it is inflated, a window at a time: a tag that the end of the
  // window cuts off moves to the front and is parsed with the next window.
  void parse(Part& part, std::uint32_t index, const ZipEntryInfo& entry) {
    lines_ = LineCounter();
    ns_.clear();
    open_.clear();
    model_seen_ = false;
    ZipEntryStream in(zip_, entry.name);
    const auto damaged = [&] {
      throw InputError(name_ + ": the model part " + clip(part.name) +
                       " cannot be inflated: the package is damaged (truncated?); re-export it");
    };
    if (!in.ok()) damaged();
    std::string window(
        std::min<std::size_t>(std::size_t{1} << 20, std::size_t{entry.inflated_size} + 1), '\0');
    std::size_t have = 0;   // bytes in the window
    std::size_t base = 0;   // offset of window[0] in the part
    std::size_t total = 0;  // bytes inflated
    for (bool end = false, first = true; !end; first = false) {
      // A construct longer than the window (a long comment) doubles it.
      if (have == window.size()) window.resize(2 * window.size());
      const std::size_t want = window.size() - have;
      const auto n = in.read(window.data() + have, want);
      if (!n) damaged();
      total += *n;
      if (total > entry.inflated_size) {
        throw InputError(name_ + ": the model part " + clip(part.name) +
                         " inflates to more than the " + std::to_string(entry.inflated_size) +
                         " bytes the package's directory declares: the package is damaged; "
                         "re-export it");
      }
      have += *n;
      end = *n < want;
      if (first && have >= 2 &&
          ((static_cast<unsigned char>(window[0]) == 0xFF &&
            static_cast<unsigned char>(window[1]) == 0xFE) ||
           (static_cast<unsigned char>(window[0]) == 0xFE &&
            static_cast<unsigned char>(window[1]) == 0xFF))) {
        fail(part, 0, "the part is UTF-16; 3MF model parts are UTF-8: re-export it");
      }
      budget_.check();
      const std::string_view view(window.data(), have);
      const std::size_t used = scan(part, index, view, base, end);
      lines_.line_at(base + used, view, base);
      base += used;
      std::memmove(window.data(), window.data() + used, have - used);
      have -= used;
    }
    const std::size_t end_line = lines_.line_at(base + have, {window.data(), have}, base);
    if (!open_.empty()) {
      fail(part, end_line,
           "the part ends before </" + clip(open_.back().qname) + "> (opened on line " +
               std::to_string(open_.back().line) +
               "): it is truncated (a damaged package?); re-export it");
    }
    if (!model_seen_) {
      fail(part, 0, "the part holds no <model> element: this is not a 3MF model part");
    }
  }

  // Handles the tags of `view` (the part's text from offset `base`); returns how much of it
  // was used: all of it, or up to a tag that the end of the text cuts off (`last`: an error).
  std::size_t scan(Part& part, std::uint32_t index, std::string_view view, std::size_t base,
                   bool last) {
    view_ = view;
    view_base_ = base;
    XmlScanner xs(view);
    Tag tag;
    while (xs.next(tag)) {
      budget_.tick();
      tag_pos_ = base + tag.begin;
      if (xs.dtd_at() != std::string::npos) dtd(part, xs, base);
      element(part, index, tag);
    }
    if (xs.dtd_at() != std::string::npos) dtd(part, xs, base);
    if (!xs.unterminated()) return view.size();
    if (last) {
      tag_pos_ = base + view.size();
      fail(part, here(),
           "the part ends inside a tag or comment: it is truncated (a damaged package?); "
           "re-export it");
    }
    return xs.incomplete_at();
  }

  [[noreturn]] void dtd(const Part& part, const XmlScanner& xs, std::size_t base) {
    tag_pos_ = base + xs.dtd_at();
    fail(part, here(),
         "the part holds a DTD (<!DOCTYPE or <!ENTITY), which 3MF forbids: re-export the file");
  }

  // A closing tag: it must close the innermost open element.
  void close_element(Part& part, const Tag& tag) {
    if (open_.empty() || open_.back().qname != tag.qname) {
      fail(part, here(),
           "</" + clip(tag.qname) + "> " +
               (open_.empty() ? std::string("closes no element")
                              : "does not close <" + clip(open_.back().qname) + "> of line " +
                                    std::to_string(open_.back().line)) +
               ": the XML is malformed (a damaged file?); re-export it");
    }
    ns_.resize(open_.back().ns_mark);
    open_.pop_back();
  }

  // The document's root element, which must be 3MF's <model>.
  void open_root(Part& part, const Tag& tag) {
    if (model_seen_) {
      fail(part, here(),
           "a second root element <" + clip(tag.qname) +
               "> after </model>: the XML is malformed; re-export it");
    }
    if (tag.name != "model") {
      fail(part, here(),
           "the root element is <" + clip(tag.qname) +
               ">, not 3MF's <model>: this is not a 3MF model part");
    }
    core_uri_ = std::string(uri_of(xml::prefix_of(tag.qname)));
    if (!core_uri_.empty() && core_uri_.front() == '?') {
      raw_.warnings.push_back(part.name + ": the namespace prefix of <" + clip(tag.qname) +
                              "> is not declared: read as 3MF core");
    } else if (!core_uri_.empty() && core_uri_ != kCoreNs) {
      raw_.warnings.push_back(part.name + ": the <model> is in the namespace '" +
                              clip(core_uri_, 200) + "', not 3MF's core namespace " +
                              std::string(kCoreNs) + ": read as 3MF core");
    }
    model_seen_ = true;
  }

  // What an opened element of this kind adds to the model.
  void open_kind(Part& part, std::uint32_t index, Kind kind) {
    const bool root = index == 0;
    switch (kind) {
      case Kind::kModel:
        read_unit(part, root);
        break;
      case Kind::kObject:
        start_object(part);
        break;
      case Kind::kMesh: {
        Object& o = part.objects.back();
        if (o.has_mesh) {
          fail(part, here(),
               object_label(part, o.id_text) +
                   " has a second <mesh>; a 3MF object has one: the file is corrupt; re-export "
                   "it");
        }
        o.has_mesh = true;
        break;
      }
      case Kind::kVertex:
        vertex(part);
        break;
      case Kind::kTriangle:
        triangle(part);
        break;
      case Kind::kComponent: {
        Object& o = part.objects.back();
        Ref ref;
        ref.owner = o.id_text;
        read_ref(part, index,
                 "component " + std::to_string(o.components.size()) + " of " +
                     object_label(part, o.id_text),
                 ref);
        o.components.push_back(std::move(ref));
        break;
      }
      case Kind::kBuild:
        if (root) {
          build_seen_ = true;
          build_line_ = here();
        }
        break;
      case Kind::kItem:
        if (root) {
          Ref ref;
          ref.item = static_cast<std::int64_t>(items_.size());
          read_ref(part, index, "build item " + std::to_string(items_.size()), ref);
          items_.push_back(std::move(ref));
        }
        break;
      default:
        break;
    }
  }

  void element(Part& part, std::uint32_t index, const Tag& tag) {
    if (tag.closing) {
      close_element(part, tag);
      return;
    }
    if (tag.qname.empty()) {
      fail(part, here(), "a '<' that starts no element: the XML is malformed; re-export it");
    }
    const auto mark = static_cast<std::uint32_t>(ns_.size());
    attrs_.clear();
    const bool attrs_ok = xml::for_each_attr(tag.attrs, [&](std::string_view k,
                                                            std::string_view v) {
      if (k.size() >= 5 && k.compare(0, 5, "xmlns") == 0 && (k.size() == 5 || k[5] == ':')) {
        ns_.emplace_back(k.size() == 5 ? std::string() : std::string(k.substr(6)), std::string(v));
      } else {
        attrs_.emplace_back(k, v);
      }
    });
    if (!attrs_ok) {
      fail(part, here(),
           "<" + clip(tag.qname) +
               "> has a malformed attribute (each is name=\"value\"): the XML is malformed; "
               "re-export it");
    }
    Kind kind = Kind::kOther;
    if (open_.empty()) {
      open_root(part, tag);
      kind = Kind::kModel;
    } else if (open_.back().kind != Kind::kOther && is_core(xml::prefix_of(tag.qname))) {
      kind = classify(open_.back().kind, tag.name);
    }
    open_kind(part, index, kind);
    if (tag.self_closing) {
      ns_.resize(mark);
    } else {
      open_.push_back({std::string(tag.qname), kind, mark, here()});
    }
  }

  void start_object(Part& part) {
    const auto id = get("id");
    const auto v = id ? parse_index(*id) : std::nullopt;
    if (!v) {
      fail(part, here(),
           std::string("an <object> ") +
               (id ? "with id=\"" + clip(*id) + "\", not an object id"
                   : std::string("without an id")) +
               ": the file is corrupt; re-export it");
    }
    const auto [it, fresh] =
        part.by_id.try_emplace(*v, static_cast<std::uint32_t>(part.objects.size()));
    if (!fresh) {
      fail(part, here(),
           "a second " + object_label(part, *id) + " (the first is on line " +
               std::to_string(part.objects[it->second].line) +
               "); object ids are unique: the file is corrupt; re-export it");
    }
    Object o;
    o.id = *v;
    o.id_text = std::string(*id);
    o.line = here();
    part.objects.push_back(std::move(o));
  }

  void vertex(Part& part) {
    Object& o = part.objects.back();
    double c[3] = {0, 0, 0};
    int have = 0;
    for (const auto& [k, v] : attrs_) {
      if (k.size() != 1 || k[0] < 'x' || k[0] > 'z') continue;
      const int axis = k[0] - 'x';
      const Num r = parse_number(v, c[axis]);
      if (r != Num::kOk) {
        fail(part, here(),
             object_label(part, o.id_text) + ", vertex " + std::to_string(o.vertices.size()) +
                 ": " + std::string(k) + "=\"" + clip(v) + "\" is " +
                 (r == Num::kOutOfRange ? "beyond the range of a double" : "not a number") +
                 ": the file is corrupt; re-export it");
      }
      have |= 1 << axis;
    }
    if (have != 7) {
      const char* missing = (have & 1) == 0 ? "x" : (have & 2) == 0 ? "y" : "z";
      fail(part, here(),
           object_label(part, o.id_text) + ", vertex " + std::to_string(o.vertices.size()) +
               " has no " + missing + " coordinate: the file is corrupt; re-export it");
    }
    o.vertices.emplace_back(c[0], c[1], c[2]);
  }

  void triangle(Part& part) {
    Object& o = part.objects.back();
    std::optional<std::string_view> vals[3];
    for (const auto& [k, v] : attrs_) {
      if (k.size() == 2 && k[0] == 'v' && k[1] >= '1' && k[1] <= '3') vals[k[1] - '1'] = v;
    }
    if (o.triangles.empty()) {
      // A closed mesh has about twice as many triangles as vertices.
      o.triangles.reserve(std::min<std::size_t>(2 * o.vertices.size() + 16, std::size_t{1} << 26));
    }
    Tri t{};
    for (int i = 0; i < 3; ++i) {
      const auto idx = vals[i] ? parse_index(*vals[i]) : std::nullopt;
      if (!idx || *idx >= o.vertices.size()) {
        const std::string key = "v" + std::to_string(i + 1);
        fail(part, here(),
             object_label(part, o.id_text) + ", triangle " + std::to_string(o.triangles.size()) +
                 ": " +
                 (!vals[i] ? key + " is missing"
                  : idx    ? key + "=\"" + clip(*vals[i]) + "\" is beyond the object's " +
                              std::to_string(o.vertices.size()) + " vertices"
                        : key + "=\"" + clip(*vals[i]) + "\" is not a vertex index") +
                 ": the file is corrupt; re-export it");
      }
      t[i] = static_cast<std::uint32_t>(*idx);
    }
    o.triangles.push_back(t);
  }

  // --- resolving and instancing ----------------------------------------------------------------

  std::string ref_label(const Ref& r) const {
    return r.item >= 0 ? "build item " + std::to_string(r.item)
                       : "a component of " + object_label(*parts_[r.in_part], r.owner);
  }

  Object& object(const Ref& r) { return parts_[r.part]->objects[r.target]; }

  Object& resolve(Ref& r) {
    if (r.target != UINT32_MAX) return object(r);
    Part& q = *parts_[r.part];
    const auto it = q.by_id.find(r.id);
    if (it == q.by_id.end()) {
      std::string ids;
      for (std::size_t i = 0; i < q.objects.size() && i < 8; ++i) {
        ids += (i == 0 ? "" : ", ") + clip(q.objects[i].id_text);
      }
      if (q.objects.size() > 8) ids += ", ...";
      fail(*parts_[r.in_part], r.line,
           ref_label(r) + " refers to object " + clip(r.id_text) +
               (r.part == r.in_part ? std::string() : " of " + clip(q.name)) + ", which " +
               (r.part == r.in_part ? std::string("the model part") : clip(q.name)) +
               " does not define (" +
               (ids.empty() ? std::string("it defines no object") : "its objects: " + ids) +
               "): the file is corrupt; re-export it");
    }
    r.target = it->second;
    return q.objects[r.target];
  }

  // The instanced size of `o` (its mesh and, recursively, its components'), memoised.
  void count(Part& part, Object& o, int depth) {
    if (o.state == 2) return;
    o.state = 1;
    path_.push_back(&o);
    std::uint64_t nv = o.vertices.size(), nt = o.triangles.size();
    if (!o.has_mesh && o.components.empty()) ++empty_objects_;
    for (auto& c : o.components) {
      budget_.tick();
      Object& target = resolve(c);
      if (target.state == 1) {
        std::string chain;
        const auto from = std::find(path_.begin(), path_.end(), &target);
        for (auto p = from; p != path_.end(); ++p) chain += clip((*p)->id_text) + " -> ";
        chain += clip(target.id_text);
        fail(part, c.line,
             "the components form a cycle (objects " + chain +
                 "): an object cannot contain itself; the file is corrupt; re-export it");
      }
      if (depth + 1 >= kMaxDepth) {
        fail(part, c.line,
             "components nest deeper than " + std::to_string(kMaxDepth) + " levels (at " +
                 object_label(part, o.id_text) +
                 "): pickplan reads at most that many; flatten the assembly and re-export it");
      }
      count(*parts_[c.part], target, depth + 1);
      nv = sat_add(nv, target.out_vertices);
      nt = sat_add(nt, target.out_triangles);
    }
    o.out_vertices = nv;
    o.out_triangles = nt;
    o.state = 2;
    path_.pop_back();
  }

  void emit(const Object& o, const Affine& xf) {
    const auto base = static_cast<std::uint32_t>(raw_.vertices.size());
    for (const auto& v : o.vertices) {
      budget_.tick();
      raw_.vertices.push_back(xf.identity ? v : xf.apply(v));
    }
    // A mirroring transform turns the triangles inside out: 3MF keeps the volume's sign.
    const bool flip = !xf.identity && xf.det() < 0;
    for (const auto& t : o.triangles) {
      budget_.tick();
      raw_.triangles.push_back(flip ? Tri{base + t[0], base + t[2], base + t[1]}
                                    : Tri{base + t[0], base + t[1], base + t[2]});
    }
    for (const auto& c : o.components) {
      emit(parts_[c.part]->objects[c.target], xf.after(c.xf));
    }
  }

  std::span<const std::uint8_t> zip_;
  std::string name_;
  LoadBudget budget_;
  std::vector<ZipEntryInfo> entries_;
  std::vector<std::unique_ptr<Part>> parts_;
  // The part being parsed: its open elements, namespace bindings (prefix, namespace), the
  // current tag's attributes, the text in view and the current tag's offset.
  std::vector<Open> open_;
  std::vector<std::pair<std::string, std::string>> ns_;
  std::vector<std::pair<std::string_view, std::string_view>> attrs_;
  std::string_view view_;
  std::size_t view_base_ = 0, tag_pos_ = 0;
  LineCounter lines_;
  bool model_seen_ = false;
  std::string core_uri_;  // the namespace of the part's <model>
  // The root part's build.
  std::vector<Ref> items_;
  bool build_seen_ = false;
  std::size_t build_line_ = 0;
  std::string root_unit_;
  // Resolving.
  std::vector<const Object*> path_;
  std::size_t empty_objects_ = 0, singular_ = 0;
  RawMesh raw_;
};

}  // namespace

RawMesh read_3mf(std::span<const std::uint8_t> bytes, std::string_view name,
                 const LoadLimits& limits) {
  return Reader(bytes, name, limits).read();
}

}  // namespace pickplan::geometry::detail
