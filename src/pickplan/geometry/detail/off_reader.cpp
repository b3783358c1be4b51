// Strict OFF reader (Geomview ASCII OFF). Records are lines; `#` starts a comment anywhere
// and blank lines are skipped. Every malformed input gives an InputError that names the
// file and the line; the vertex and face counts of the header are checked against the
// records that follow.
#include <charconv>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "pickplan/core/error.hpp"
#include "pickplan/geometry/detail/readers.hpp"

namespace pickplan::geometry::detail {
namespace {

bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

// One non-empty line with its comment removed, split into tokens.
struct Record {
  std::size_t line = 0;
  std::vector<std::string_view> tokens;
};

class Lines {
 public:
  explicit Lines(std::span<const std::uint8_t> b)
      : p_(reinterpret_cast<const char*>(b.data())), end_(p_ + b.size()) {}

  /// The next record; false at the end of the file.
  bool next(Record& r) {
    while (p_ < end_) {
      ++line_;
      const char* s = p_;
      while (p_ < end_ && *p_ != '\n') ++p_;
      const char* e = p_;
      if (p_ < end_) ++p_;  // the '\n'
      r.line = line_;
      r.tokens.clear();
      for (const char* q = s; q < e && *q != '#';) {
        while (q < e && is_blank(*q)) ++q;
        if (q >= e || *q == '#') break;
        const char* t = q;
        while (q < e && !is_blank(*q) && *q != '#') ++q;
        r.tokens.emplace_back(t, static_cast<std::size_t>(q - t));
      }
      if (!r.tokens.empty()) return true;
    }
    return false;
  }

 private:
  const char* p_;
  const char* end_;
  std::size_t line_ = 0;
};

std::string clip(std::string_view s) {
  std::string out(s.substr(0, 40));
  for (auto& c : out) {
    if (static_cast<unsigned char>(c) < 32 || static_cast<unsigned char>(c) > 126) c = '?';
  }
  return s.size() > 40 ? out + "..." : out;
}

bool parse_uint(std::string_view t, std::uint64_t& v) {
  if (!t.empty() && t.front() == '+') t.remove_prefix(1);
  if (t.empty()) return false;
  auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
  if (ec == std::errc::result_out_of_range) {
    v = std::numeric_limits<std::uint64_t>::max();
    return true;
  }
  return ec == std::errc() && ptr == t.data() + t.size();
}

bool parse_double(std::string_view t, double& v) {
  if (!t.empty() && t.front() == '+') t.remove_prefix(1);
  auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
  if (ec == std::errc::result_out_of_range) {
    v = (!t.empty() && t.front() == '-') ? -std::numeric_limits<double>::infinity()
                                         : std::numeric_limits<double>::infinity();
    return true;
  }
  return ec == std::errc() && ptr == t.data() + t.size();
}

// The header keyword: [ST][C][N][4][n]OFF.
struct Header {
  bool homogeneous = false;        // 4OFF: x y z w
  bool dimension_follows = false;  // nOFF: the dimension comes before the counts
};

bool parse_header_word(std::string_view w, Header& h) {
  if (w.size() < 3 || w.substr(w.size() - 3) != "OFF") return false;
  w.remove_suffix(3);
  if (w.starts_with("ST")) w.remove_prefix(2);
  if (w.starts_with("C")) w.remove_prefix(1);
  if (w.starts_with("N")) w.remove_prefix(1);
  if (w.starts_with("4")) {
    h.homogeneous = true;
    w.remove_prefix(1);
  }
  if (w.starts_with("n")) {
    h.dimension_follows = true;
    w.remove_prefix(1);
  }
  return w.empty();
}

class OffParser {
 public:
  OffParser(std::span<const std::uint8_t> b, std::string_view name, const LoadLimits& limits)
      : lines_(b), name_(name), size_(b.size()), budget_(name, limits) {}

  RawMesh parse() {
    RawMesh m;
    m.format = "off";
    m.indexed = true;
    read_counts();
    // A vertex record takes at least 6 bytes, a face record 8: the counts cannot make the
    // reader reserve more than the file could hold.
    m.vertices.reserve(static_cast<std::size_t>(std::min<std::uint64_t>(nv_, size_ / 6)));
    m.triangles.reserve(static_cast<std::size_t>(std::min<std::uint64_t>(nf_, size_ / 8)));
    for (std::uint64_t i = 0; i < nv_; ++i) {
      budget_.tick();
      if (!lines_.next(rec_)) truncated("vertices", i, nv_);
      m.vertices.push_back(read_vertex(i));
    }
    for (std::uint64_t f = 0; f < nf_; ++f) {
      budget_.tick();
      if (!lines_.next(rec_)) truncated("faces", f, nf_);
      read_face(f, m);
    }
    if (lines_.next(rec_)) {
      fail(rec_.line, "more records than the header declares (" + std::to_string(nv_) +
                          " vertices and " + std::to_string(nf_) + " faces on line " +
                          std::to_string(counts_line_) +
                          "): the counts are wrong or the file holds two meshes; fix the counts");
    }
    if (m.ignored_primitives > 0) {
      m.warnings.push_back("skipped " + std::to_string(m.ignored_primitives) +
                           " face(s) with fewer than 3 corners (points/lines); only polygons "
                           "are used");
    }
    return m;
  }

 private:
  [[noreturn]] void fail(std::size_t line, const std::string& what) const {
    throw InputError(std::string(name_) + ":" + std::to_string(line) + ": " + what);
  }
  [[noreturn]] void truncated(const char* what, std::uint64_t got, std::uint64_t want) const {
    throw InputError(std::string(name_) + ": the file ends after " + std::to_string(got) + " of " +
                     std::to_string(want) + " " + what + " declared on line " +
                     std::to_string(counts_line_) +
                     ": the file is truncated or its counts are wrong; re-export it");
  }

  std::uint64_t count(std::size_t k, const char* what) const {
    std::uint64_t v = 0;
    if (k >= rec_.tokens.size()) {
      fail(rec_.line, std::string("the ") + what +
                          " count is missing (the counts line is: vertices faces [edges])");
    }
    if (!parse_uint(rec_.tokens[k], v)) {
      fail(rec_.line, std::string("the ") + what + " count '" + clip(rec_.tokens[k]) +
                          "' is not a non-negative integer");
    }
    return v;
  }

  // Moves to the next token of the header: the rest of the current record, else the next
  // record. Returns its index in rec_.tokens.
  std::size_t next_header_token(std::size_t k, const char* missing) {
    if (k < rec_.tokens.size()) return k;
    if (!lines_.next(rec_)) {
      throw InputError(std::string(name_) + ": the file ends after its header; " + missing +
                       " missing");
    }
    return 0;
  }

  void read_counts() {
    if (!lines_.next(rec_)) throw InputError(std::string(name_) + ": the file holds no records");
    std::size_t k = 0;
    std::uint64_t dummy = 0;
    if (!parse_uint(rec_.tokens[0], dummy)) {  // the header keyword is optional
      if (!parse_header_word(rec_.tokens[0], header_)) {
        fail(rec_.line, "expected the OFF header (OFF, COFF, NOFF, 4OFF, ...), found '" +
                            clip(rec_.tokens[0]) + "'");
      }
      if (rec_.tokens.size() > 1 && rec_.tokens[1] == "BINARY") {
        fail(rec_.line, "binary OFF is not supported; convert the file to ASCII OFF, STL or PLY");
      }
      k = 1;
      if (header_.dimension_follows) {
        k = next_header_token(k, "the dimension (nOFF) is");
        std::uint64_t dim = 0;
        if (!parse_uint(rec_.tokens[k], dim) || dim != 3) {
          fail(rec_.line, "nOFF with dimension '" + clip(rec_.tokens[k]) +
                              "': only 3-dimensional meshes are supported");
        }
        ++k;
      }
      k = next_header_token(k, "the vertex and face counts are");
    }
    counts_line_ = rec_.line;
    nv_ = count(k, "vertex");
    nf_ = count(k + 1, "face");
    if (nv_ >= UINT32_MAX) fail(rec_.line, "more than 4 billion vertices");
  }

  Vec3 read_vertex(std::uint64_t i) const {
    const std::size_t need = header_.homogeneous ? 4 : 3;
    if (rec_.tokens.size() < need) {
      fail(rec_.line, "vertex " + std::to_string(i) + " needs " + std::to_string(need) +
                          " coordinates, found " + std::to_string(rec_.tokens.size()) +
                          " (a vertex record is one line)");
    }
    double c[4] = {0, 0, 0, 1};
    for (std::size_t k = 0; k < need; ++k) {
      if (!parse_double(rec_.tokens[k], c[k])) {
        fail(rec_.line,
             "vertex " + std::to_string(i) + ": '" + clip(rec_.tokens[k]) + "' is not a number");
      }
    }
    if (header_.homogeneous) {
      if (c[3] == 0) fail(rec_.line, "vertex " + std::to_string(i) + " has w = 0 (4OFF)");
      return Vec3(c[0] / c[3], c[1] / c[3], c[2] / c[3]);
    }
    return Vec3(c[0], c[1], c[2]);
  }

  void read_face(std::uint64_t f, RawMesh& m) const {
    const std::string face = "face " + std::to_string(f);
    std::uint64_t n = 0;
    if (!parse_uint(rec_.tokens[0], n)) {
      fail(rec_.line, face + ": the corner count '" + clip(rec_.tokens[0]) +
                          "' is not a non-negative integer");
    }
    if (n == 0) fail(rec_.line, face + " has 0 corners");
    if (n > rec_.tokens.size() - 1) {
      fail(rec_.line, face + " declares " + std::to_string(n) + " corners but lists " +
                          std::to_string(rec_.tokens.size() - 1) +
                          " indices (a face record is one line)");
    }
    const std::size_t extra = rec_.tokens.size() - 1 - n;
    if (extra > 4) {
      fail(rec_.line, face + " declares " + std::to_string(n) + " corners but the line has " +
                          std::to_string(extra) +
                          " more values (at most 4, a colour, may follow the indices): the "
                          "corner count is wrong");
    }
    for (std::size_t k = 0; k < extra; ++k) {
      double c = 0;
      if (!parse_double(rec_.tokens[1 + n + k], c)) {
        fail(rec_.line,
             face + ": colour value '" + clip(rec_.tokens[1 + n + k]) + "' is not a number");
      }
    }
    idx_.resize(n);
    for (std::size_t k = 0; k < n; ++k) {
      const std::string_view t = rec_.tokens[1 + k];
      std::uint64_t v = 0;
      if (!parse_uint(t, v)) {
        fail(rec_.line, face + ": vertex index '" + clip(t) + "' is not a non-negative integer");
      }
      if (v >= nv_) {
        fail(rec_.line, face + " refers to vertex " + std::string(t) + ", but the file has " +
                            std::to_string(nv_) + " vertices (0 to " +
                            std::to_string(nv_ == 0 ? 0 : nv_ - 1) +
                            "): the file is corrupt; re-export it");
      }
      idx_[k] = static_cast<std::uint32_t>(v);
    }
    if (n < 3) {
      ++m.ignored_primitives;
      return;
    }
    for (std::size_t k = 1; k + 1 < n; ++k) m.triangles.push_back({idx_[0], idx_[k], idx_[k + 1]});
  }

  Lines lines_;
  std::string_view name_;
  std::size_t size_;
  Record rec_;
  Header header_;
  std::uint64_t nv_ = 0, nf_ = 0;
  std::size_t counts_line_ = 0;
  LoadBudget budget_;
  mutable std::vector<std::uint32_t> idx_;
};

}  // namespace

RawMesh read_off(std::span<const std::uint8_t> bytes, std::string_view name,
                 const LoadLimits& limits) {
  if (bytes.empty()) throw InputError(std::string(name) + ": the file is empty");
  return OffParser(bytes, name, limits).parse();
}

}  // namespace pickplan::geometry::detail
