// What assimp does not tell or check, read from the file itself before the import:
// the unit a COLLADA file declares and face indices that assimp would wrap silently to 32
// bits (ASCII PLY, COLLADA `<p>`); a 3MF package is checked by reading it with pickplan's
// own reader (threemf_reader.cpp). Runs inside the import's child process, like assimp.
// Also the zip reading that 3MF packages need.
#include <zlib.h>

#include <algorithm>
#include <charconv>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "pickplan/core/error.hpp"
#include "pickplan/geometry/detail/readers.hpp"
#include "pickplan/geometry/detail/xml_scan.hpp"

namespace pickplan::geometry::detail {
namespace {

using xml::attr;
using xml::clip;
using xml::iequals;
using xml::is_space;
using xml::line_of;
using xml::parse_index;
using xml::Tag;
using xml::trim;
using xml::XmlScanner;

std::uint32_t u16(const std::uint8_t* p) { return p[0] | (std::uint32_t{p[1]} << 8); }
std::uint32_t u32(const std::uint8_t* p) {
  return p[0] | (std::uint32_t{p[1]} << 8) | (std::uint32_t{p[2]} << 16) |
         (std::uint32_t{p[3]} << 24);
}

// --- zip ------------------------------------------------------------------------------
struct ZipEntry {
  std::string_view name;
  std::uint32_t method, csize, usize, local;
};

// Calls fn(entry) for each central-directory entry until it returns true. False when the
// archive's directory cannot be read.
template <class F>
bool walk_zip(std::span<const std::uint8_t> zip, F fn) {
  constexpr std::size_t kEocd = 22;
  if (zip.size() < kEocd) return false;
  // The end-of-central-directory record is in the last 64 KiB + 22 bytes (its comment).
  std::size_t eocd = std::string_view::npos;
  const std::size_t lowest = zip.size() > kEocd + 65535 ? zip.size() - kEocd - 65535 : 0;
  for (std::size_t i = zip.size() - kEocd + 1; i-- > lowest;) {
    if (u32(zip.data() + i) == 0x06054b50) {
      eocd = i;
      break;
    }
  }
  if (eocd == std::string_view::npos) return false;
  const std::uint32_t entries = u16(zip.data() + eocd + 10);
  std::size_t p = u32(zip.data() + eocd + 16);
  for (std::uint32_t n = 0; n < entries; ++n) {
    if (p + 46 > zip.size() || u32(zip.data() + p) != 0x02014b50) return false;
    const std::uint8_t* c = zip.data() + p;
    const std::uint32_t nlen = u16(c + 28), xlen = u16(c + 30), clen = u16(c + 32);
    if (p + 46 + nlen > zip.size()) return false;
    const ZipEntry e{{reinterpret_cast<const char*>(c + 46), nlen},
                     u16(c + 10),
                     u32(c + 20),
                     u32(c + 24),
                     u32(c + 42)};
    p += 46 + nlen + xlen + clen;
    if (fn(e)) return true;
  }
  return true;
}

// --- COLLADA -----------------------------------------------------------------------------
void probe_dae(std::string_view text, const std::string& nm, RawMesh& raw) {
  XmlScanner xs(text);
  Tag tag;
  bool in_asset = false, unit_done = false;
  std::string primitive;  // triangles, polylist, polygons, ...
  std::uint64_t stride = 1, face = 0;
  std::vector<std::uint64_t> vcount;
  raw.unit_metres = 1.0;  // COLLADA's default <unit meter="1">
  raw.unit_declared = "COLLADA without <unit> (metre by the specification)";
  while (xs.next(tag)) {
    if (tag.name == "asset") {
      in_asset = !tag.closing && !unit_done;
      if (tag.closing) unit_done = true;
      continue;
    }
    if (tag.closing) continue;
    if (in_asset && tag.name == "unit") {
      unit_done = true;
      const auto meter = attr(tag.attrs, "meter");
      const auto name = attr(tag.attrs, "name");
      raw.unit_declared = "COLLADA <unit" + (name ? " name=\"" + clip(*name) + "\"" : "") +
                          (meter ? " meter=\"" + clip(*meter) + "\"" : "") + ">";
      double m = 1.0;
      if (meter) {
        const auto v = trim(*meter);
        auto [ptr, ec] = std::from_chars(v.data(), v.data() + v.size(), m);
        if (ec != std::errc() || ptr != v.data() + v.size() || !std::isfinite(m) || m <= 0) m = 0;
      }
      raw.unit_metres = m;
      continue;
    }
    const auto& n = tag.name;
    if (n == "triangles" || n == "polylist" || n == "polygons" || n == "tristrips" ||
        n == "trifans") {
      primitive = std::string(n);
      stride = 1;
      face = 0;
      vcount.clear();
      continue;
    }
    if (n == "input" && !primitive.empty()) {
      const auto off = attr(tag.attrs, "offset");
      const auto o = off ? parse_index(*off) : std::nullopt;
      if (o && *o < 1024) stride = std::max<std::uint64_t>(stride, *o + 1);
      continue;
    }
    if (n == "vcount" && primitive == "polylist") {
      const std::string_view body = xs.text();
      for (std::size_t i = 0; i < body.size();) {
        while (i < body.size() && is_space(body[i])) ++i;
        const std::size_t s = i;
        while (i < body.size() && !is_space(body[i])) ++i;
        if (i > s) vcount.push_back(parse_index(body.substr(s, i - s)).value_or(0));
      }
      continue;
    }
    if ((n != "p" && n != "h") || primitive.empty()) continue;
    const std::string_view body = xs.text();
    std::uint64_t k = 0, poly = 0, corner_end = vcount.empty() ? 0 : vcount[0] * stride;
    for (std::size_t i = 0; i < body.size(); ++k) {
      while (i < body.size() && is_space(body[i])) ++i;
      const std::size_t s = i;
      while (i < body.size() && !is_space(body[i])) ++i;
      if (i == s) break;
      while (!vcount.empty() && k >= corner_end && poly + 1 < vcount.size()) {
        corner_end += vcount[++poly] * stride;
      }
      const std::string_view tok = body.substr(s, i - s);
      const auto idx = parse_index(tok);
      if (idx && *idx <= UINT32_MAX) continue;
      std::string f;
      if (primitive == "triangles") {
        f = "face " + std::to_string(k / (3 * stride));
      } else if (primitive == "polylist") {
        f = "face " + std::to_string(poly);
      } else {
        f = "face " + std::to_string(face);
      }
      throw InputError(nm + ":" + std::to_string(line_of(text, xs.pos() + s)) + ": <" + primitive +
                       "> " + f + ": index '" + clip(tok) + "' " +
                       (idx ? "does not fit in 32 bits (it would wrap to another vertex)"
                            : std::string("is not a non-negative integer")) +
                       ": the file is corrupt; re-export it");
    }
    ++face;
  }
}

// --- ASCII PLY ---------------------------------------------------------------------------
class PlyTokens {
 public:
  explicit PlyTokens(std::string_view t, std::size_t pos) : t_(t), pos_(pos) {}
  bool next(std::string_view& tok) {
    while (pos_ < t_.size() && is_space(t_[pos_])) {
      if (t_[pos_] == '\n') ++line_;
      ++pos_;
    }
    const std::size_t s = pos_;
    while (pos_ < t_.size() && !is_space(t_[pos_])) ++pos_;
    tok = t_.substr(s, pos_ - s);
    return !tok.empty();
  }
  std::size_t line() const { return line_; }
  void set_line(std::size_t l) { line_ = l; }

 private:
  std::string_view t_;
  std::size_t pos_;
  std::size_t line_ = 1;
};

struct PlyProperty {
  bool list = false;
  std::string name;
};
struct PlyElement {
  std::string name;
  std::uint64_t count = 0;
  std::vector<PlyProperty> props;
};

void probe_ply(std::string_view text, const std::string& nm) {
  std::vector<PlyElement> elems;
  std::size_t pos = 0, line = 0;
  bool ascii = false, ended = false;
  while (pos < text.size() && !ended) {
    const std::size_t nl = text.find('\n', pos);
    const std::size_t e = nl == std::string_view::npos ? text.size() : nl;
    const std::string_view l = trim(text.substr(pos, e - pos));
    pos = e + 1;
    ++line;
    std::vector<std::string_view> w;
    for (std::size_t i = 0; i < l.size();) {
      while (i < l.size() && is_space(l[i])) ++i;
      const std::size_t s = i;
      while (i < l.size() && !is_space(l[i])) ++i;
      if (i > s) w.push_back(l.substr(s, i - s));
    }
    if (w.empty()) continue;
    if (w[0] == "format") {
      ascii = w.size() > 1 && w[1] == "ascii";
    } else if (w[0] == "element" && w.size() >= 3) {
      elems.push_back({std::string(w[1]), parse_index(w[2]).value_or(0), {}});
    } else if (w[0] == "property" && !elems.empty()) {
      const bool list = w.size() >= 5 && w[1] == "list";
      elems.back().props.push_back({list, std::string(w.back())});
    } else if (w[0] == "end_header") {
      ended = true;
    }
  }
  if (!ascii || !ended) return;  // binary indices are 32-bit at most: assimp checks them
  std::uint64_t vertices = 0;
  for (const auto& el : elems) {
    if (el.name == "vertex") vertices = el.count;
  }
  PlyTokens tk(text, pos > text.size() ? text.size() : pos);
  tk.set_line(line + 1);
  std::string_view tok;
  for (const auto& el : elems) {
    if (el.props.empty()) continue;  // nothing to read, however many instances it claims
    const bool face = el.name == "face";
    for (std::uint64_t i = 0; i < el.count; ++i) {
      for (const auto& p : el.props) {
        if (!tk.next(tok)) return;  // short body: assimp reports it
        if (!p.list) continue;
        const auto n = parse_index(tok);
        if (!n) return;
        const bool indices = face && (p.name == "vertex_indices" || p.name == "vertex_index");
        for (std::uint64_t k = 0; k < *n; ++k) {
          if (!tk.next(tok)) return;
          if (!indices) continue;
          const auto idx = parse_index(tok);
          if (idx && *idx < vertices) continue;
          throw InputError(
              nm + ":" + std::to_string(tk.line()) + ": face " + std::to_string(i) +
              " refers to vertex " + clip(tok) + ", but the file has " + std::to_string(vertices) +
              " vertices" +
              (idx && *idx > UINT32_MAX ? " (the index does not fit in 32 bits)" : std::string()) +
              ": the file is corrupt; re-export it");
        }
      }
    }
  }
}

std::string_view as_text(std::span<const std::uint8_t> b) {
  return {reinterpret_cast<const char*>(b.data()), b.size()};
}

}  // namespace

namespace {

// An entry's stored bytes, as its local header places them.
struct StoredEntry {
  std::span<const std::uint8_t> data;
  std::uint32_t method = 0;
  std::uint32_t usize = 0;
};

std::optional<StoredEntry> locate(std::span<const std::uint8_t> zip, std::string_view entry) {
  std::optional<ZipEntry> found;
  const bool ok = walk_zip(zip, [&](const ZipEntry& e) {
    if (iequals(e.name, entry)) found = e;
    return found.has_value();
  });
  if (!ok || !found) return std::nullopt;
  const ZipEntry& e = *found;
  if (e.csize == 0xFFFFFFFFu || e.local == 0xFFFFFFFFu) return std::nullopt;  // zip64
  if (std::size_t{e.local} + 30 > zip.size() || u32(zip.data() + e.local) != 0x04034b50) {
    return std::nullopt;
  }
  const std::size_t data =
      std::size_t{e.local} + 30 + u16(zip.data() + e.local + 26) + u16(zip.data() + e.local + 28);
  if (data > zip.size() || e.csize > zip.size() - data) return std::nullopt;
  if (e.method != 0 && e.method != 8) return std::nullopt;
  return StoredEntry{zip.subspan(data, e.csize), e.method, e.usize};
}

}  // namespace

struct ZipEntryStream::Impl {
  StoredEntry e;
  z_stream zs{};
  bool inflating = false;  // zs is initialised
  bool ended = false;
  std::size_t pos = 0;  // of a stored entry
  ~Impl() {
    if (inflating) inflateEnd(&zs);
  }
};

ZipEntryStream::ZipEntryStream(std::span<const std::uint8_t> zip, std::string_view entry) {
  const auto e = locate(zip, entry);
  if (!e) return;
  auto impl = std::make_unique<Impl>();
  impl->e = *e;
  if (e->method == 8) {
    if (inflateInit2(&impl->zs, -MAX_WBITS) != Z_OK) return;
    impl->inflating = true;
    impl->zs.next_in = const_cast<Bytef*>(e->data.data());
    impl->zs.avail_in = static_cast<uInt>(e->data.size());
  }
  impl_ = std::move(impl);
}

ZipEntryStream::~ZipEntryStream() = default;

std::uint32_t ZipEntryStream::declared_size() const { return impl_ ? impl_->e.usize : 0; }

std::optional<std::size_t> ZipEntryStream::read(char* out, std::size_t n) {
  if (!impl_) return std::nullopt;
  Impl& s = *impl_;
  if (s.e.method == 0) {
    const std::size_t m = std::min(n, s.e.data.size() - s.pos);
    std::memcpy(out, s.e.data.data() + s.pos, m);
    s.pos += m;
    return m;
  }
  std::size_t done = 0;
  while (done < n && !s.ended) {
    const auto room = static_cast<uInt>(std::min<std::size_t>(n - done, UINT_MAX));
    s.zs.next_out = reinterpret_cast<Bytef*>(out + done);
    s.zs.avail_out = room;
    const int rc = inflate(&s.zs, Z_NO_FLUSH);
    done += room - s.zs.avail_out;
    if (rc == Z_STREAM_END) {
      s.ended = true;
    } else if (rc != Z_OK) {
      return std::nullopt;  // damaged, or cut short (Z_BUF_ERROR: no input left)
    }
  }
  return done;
}

std::optional<std::string> read_zip_entry(std::span<const std::uint8_t> zip, std::string_view entry,
                                          std::size_t max_bytes) {
  ZipEntryStream in(zip, entry);
  if (!in.ok()) return std::nullopt;
  // The declared size and one byte more: an entry that inflates to its declared size (or,
  // as callers check, beyond it) takes one buffer.
  std::string out(std::min(max_bytes, std::size_t{in.declared_size()} + 1), '\0');
  std::size_t have = 0;
  while (have < max_bytes) {
    if (have == out.size()) out.resize(std::min(max_bytes, 2 * out.size()));
    const std::size_t want = out.size() - have;
    const auto n = in.read(out.data() + have, want);
    if (!n) return std::nullopt;
    have += *n;
    if (*n < want) break;
  }
  out.resize(have);
  return out;
}

std::optional<std::vector<ZipEntryInfo>> list_zip(std::span<const std::uint8_t> zip) {
  std::vector<ZipEntryInfo> out;
  const bool ok = walk_zip(zip, [&](const ZipEntry& e) {
    out.push_back({std::string(e.name), e.usize, e.method});
    return false;
  });
  if (!ok) return std::nullopt;
  return out;
}

void probe_file(std::span<const std::uint8_t> bytes, std::string_view ext, std::string_view name,
                RawMesh& raw) {
  const std::string nm(name);
  if (ext == "3mf") {
    // The whole model, read with pickplan's own reader: every index checked, and the unit.
    const RawMesh own = read_3mf(bytes, name);
    raw.unit_metres = own.unit_metres;
    raw.unit_declared = own.unit_declared;
  } else if (ext == "dae") {
    probe_dae(as_text(bytes), nm, raw);
  } else if (ext == "ply") {
    probe_ply(as_text(bytes), nm);
  } else if (ext == "gltf" || ext == "glb") {
    raw.unit_metres = 1.0;
    raw.unit_declared = "glTF (metres by the specification)";
  }
}

}  // namespace pickplan::geometry::detail
