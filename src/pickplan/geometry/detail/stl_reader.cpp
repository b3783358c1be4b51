// Strict STL reader (binary and ASCII). Every malformed input gives an InputError that
// names the file, the line (ASCII) or byte offset (binary), and what was expected.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>

#include "pickplan/core/error.hpp"
#include "pickplan/geometry/detail/readers.hpp"

namespace pickplan::geometry::detail {
namespace {

constexpr std::size_t kHeader = 84;
constexpr std::size_t kFacetBytes = 50;

float read_f32(const std::uint8_t* p) {
  float f;
  std::memcpy(&f, p, 4);
  return f;
}

std::uint32_t read_u32(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
         (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
}

bool is_space(char c) {
  return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v';
}

bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    char x = a[i], y = b[i];
    if (x >= 'A' && x <= 'Z') x = static_cast<char>(x - 'A' + 'a');
    if (y >= 'A' && y <= 'Z') y = static_cast<char>(y - 'A' + 'a');
    if (x != y) return false;
  }
  return true;
}

// Counts facets whose stored normal is NaN or disagrees with the winding.
struct NormalCheck {
  std::size_t nonfinite = 0;
  std::size_t flipped = 0;
  std::size_t zero = 0;
  void check(const Vec3& n, const Vec3& a, const Vec3& b, const Vec3& c) {
    if (!n.allFinite()) {
      ++nonfinite;
      return;
    }
    if (n.squaredNorm() == 0) ++zero;
    const Vec3 w = (b - a).cross(c - a);
    if (n.squaredNorm() > 0 && w.squaredNorm() > 0 && n.dot(w) < 0) ++flipped;
  }
  void report(RawMesh& m) const {
    if (nonfinite > 0) {
      m.warnings.push_back(std::to_string(nonfinite) +
                           " facet normal(s) are NaN/Inf (ignored; normals come from the "
                           "vertex winding)");
    }
    if (zero > 0) {
      m.warnings.push_back(std::to_string(zero) +
                           " facet normal(s) are zero (allowed by some exporters; normals come "
                           "from the vertex winding)");
    }
    if (flipped > 0) {
      m.warnings.push_back(std::to_string(flipped) +
                           " facet normal(s) point against the vertex winding (the winding "
                           "is used; `pickplan mesh repair` orients faces consistently)");
    }
  }
};

RawMesh read_binary(std::span<const std::uint8_t> b, std::uint32_t count, LoadBudget& budget) {
  RawMesh m;
  m.format = "stl-binary";
  m.indexed = false;
  m.vertices.reserve(static_cast<std::size_t>(count) * 3);
  m.triangles.reserve(count);
  NormalCheck nc;
  for (std::uint32_t f = 0; f < count; ++f) {
    budget.tick();
    const std::uint8_t* p = b.data() + kHeader + static_cast<std::size_t>(f) * kFacetBytes;
    Vec3 n(read_f32(p), read_f32(p + 4), read_f32(p + 8));
    Vec3 v[3];
    for (int k = 0; k < 3; ++k) {
      const std::uint8_t* q = p + 12 + 12 * k;
      v[k] = Vec3(read_f32(q), read_f32(q + 4), read_f32(q + 8));
    }
    nc.check(n, v[0], v[1], v[2]);
    const auto base = static_cast<std::uint32_t>(m.vertices.size());
    for (const auto& x : v) m.vertices.push_back(x);
    m.triangles.push_back({base, base + 1, base + 2});
  }
  nc.report(m);
  return m;
}

class AsciiParser {
 public:
  AsciiParser(std::span<const std::uint8_t> b, std::string_view name, LoadBudget& budget)
      : p_(reinterpret_cast<const char*>(b.data())),
        end_(p_ + b.size()),
        name_(name),
        budget_(budget) {}

  RawMesh parse() {
    RawMesh m;
    m.format = "stl-ascii";
    m.indexed = false;
    NormalCheck nc;
    int solids = 0;
    for (;;) {
      std::string_view tok = next();
      if (tok.empty()) {
        if (solids == 0) fail("expected 'solid' at the start of an ASCII STL file");
        break;
      }
      if (!iequals(tok, "solid")) {
        fail("expected 'solid', found '" + clip(tok) + "'");
      }
      ++solids;
      const std::string name = trim(rest_of_line());
      for (;;) {
        tok = next();
        if (tok.empty()) {
          fail("unexpected end of file inside solid '" + name +
               "': missing 'endsolid' (the file is truncated; re-export it)");
        }
        if (iequals(tok, "endsolid")) {
          const std::string end_name = trim(rest_of_line());
          if (!end_name.empty() && end_name != name) {
            m.warnings.push_back("line " + std::to_string(line_) + ": 'endsolid " + clip(end_name) +
                                 "' does not match 'solid " + clip(name) + "'");
          }
          break;
        }
        budget_.tick();
        if (!iequals(tok, "facet"))
          fail("expected 'facet' or 'endsolid', found '" + clip(tok) + "'");
        expect("normal");
        const Vec3 n = read_vec("facet normal");
        expect("outer");
        expect("loop");
        Vec3 v[3];
        for (int k = 0; k < 3; ++k) {
          tok = next();
          if (!iequals(tok, "vertex")) {
            if (iequals(tok, "endloop")) {
              fail("facet has " + std::to_string(k) + " vertices; STL facets have exactly 3");
            }
            fail("expected 'vertex', found '" + clip(tok) + "'");
          }
          v[k] = read_vec("vertex");
        }
        tok = next();
        if (iequals(tok, "vertex")) {
          fail(
              "facet has more than 3 vertices; STL facets are triangles (split polygons "
              "into triangles before export)");
        }
        if (!iequals(tok, "endloop")) fail("expected 'endloop', found '" + clip(tok) + "'");
        expect("endfacet");
        nc.check(n, v[0], v[1], v[2]);
        const auto base = static_cast<std::uint32_t>(m.vertices.size());
        for (const auto& x : v) m.vertices.push_back(x);
        m.triangles.push_back({base, base + 1, base + 2});
      }
    }
    nc.report(m);
    return m;
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw InputError(std::string(name_) + ":" + std::to_string(line_) + ": " + what);
  }
  static std::string clip(std::string_view s) {
    std::string out(s.substr(0, 40));
    for (auto& c : out) {
      if (static_cast<unsigned char>(c) < 32 || static_cast<unsigned char>(c) > 126) c = '?';
    }
    return s.size() > 40 ? out + "..." : out;
  }
  static std::string trim(std::string_view s) {
    while (!s.empty() && is_space(s.front())) s.remove_prefix(1);
    while (!s.empty() && is_space(s.back())) s.remove_suffix(1);
    return std::string(s);
  }
  std::string_view next() {
    while (p_ < end_ && is_space(*p_)) {
      if (*p_ == '\n') ++line_;
      ++p_;
    }
    const char* s = p_;
    while (p_ < end_ && !is_space(*p_)) ++p_;
    return {s, static_cast<std::size_t>(p_ - s)};
  }
  std::string_view rest_of_line() {
    const char* s = p_;
    while (p_ < end_ && *p_ != '\n') ++p_;
    return {s, static_cast<std::size_t>(p_ - s)};
  }
  void expect(std::string_view word) {
    const std::string_view tok = next();
    if (!iequals(tok, word)) {
      fail("expected '" + std::string(word) + "', found '" +
           (tok.empty() ? "end of file" : clip(tok)) + "'");
    }
  }
  Vec3 read_vec(const char* what) {
    Vec3 v;
    for (int i = 0; i < 3; ++i) {
      // A number must be on the same line as its keyword.
      while (p_ < end_ && is_space(*p_) && *p_ != '\n') ++p_;
      if (p_ >= end_ || *p_ == '\n' || *p_ == '\r') {
        fail(std::string("'") + what + "' needs 3 numbers, found " + std::to_string(i));
      }
      const std::string_view tok = next();
      double x = 0;
      const char* b = tok.data();
      if (!tok.empty() && *b == '+') ++b;  // from_chars rejects a leading '+'
      auto [ptr, ec] = std::from_chars(b, tok.data() + tok.size(), x);
      if (ec == std::errc::result_out_of_range) {
        x = std::numeric_limits<double>::infinity();
      } else if (ec != std::errc() || ptr != tok.data() + tok.size()) {
        fail(std::string("'") + what + "': '" + clip(tok) + "' is not a number");
      }
      v[i] = x;
    }
    return v;
  }

  const char* p_;
  const char* end_;
  std::string_view name_;
  LoadBudget& budget_;
  std::size_t line_ = 1;
};

bool starts_with_solid(std::span<const std::uint8_t> b) {
  std::size_t i = 0;
  while (i < b.size() && is_space(static_cast<char>(b[i]))) ++i;
  return b.size() - i >= 5 && iequals({reinterpret_cast<const char*>(b.data() + i), 5}, "solid");
}

}  // namespace

std::string over_budget_message(std::string_view name, double budget_s) {
  char t[32];
  std::snprintf(t, sizeof(t), "%g", budget_s);
  return std::string(name) + ": reading took longer than the " + t +
         " s budget (a malformed or enormous file?); raise the load timeout if it is really "
         "that big";
}

void LoadBudget::over() const {
  throw InputError(over_budget_message(name_, limits_.budget_s));
}

void caller_budget_ran_out(std::string_view name, double elapsed_s) {
  if (elapsed_s < 0) {
    throw BudgetExceeded(std::string(name) +
                         ": the budget ran out before the file was read; give a larger --budget");
  }
  char t[32];
  std::snprintf(t, sizeof(t), "%.2f", elapsed_s);
  throw BudgetExceeded(std::string(name) + ": the budget ran out while reading the file (" + t +
                       " s into reading); give a larger --budget");
}

void LoadBudget::check() {
  if (own_.expired()) over();
  if (limits_.deadline.expired()) caller_budget_ran_out(name_, own_.elapsed_s());
  if (limits_.progress) {
    const double t = own_.elapsed_s();
    if (t >= next_progress_s_) {
      limits_.progress(t);
      next_progress_s_ = t + 0.25;
    }
  }
}

RawMesh read_stl(std::span<const std::uint8_t> b, std::string_view name,
                 const LoadLimits& limits) {
  const std::string nm(name);
  LoadBudget budget(name, limits);
  if (b.empty()) throw InputError(nm + ": the file is empty");
  if (b.size() >= kHeader) {
    const std::uint32_t count = read_u32(b.data() + 80);
    if (kHeader + static_cast<std::uint64_t>(count) * kFacetBytes == b.size()) {
      if (count == 0) throw InputError(nm + ": binary STL with 0 triangles");
      RawMesh m = read_binary(b, count, budget);
      if (starts_with_solid(b)) {
        m.warnings.push_back(
            "binary STL whose header starts with 'solid': other programs may "
            "misread it as ASCII STL; re-export with another header");
      }
      return m;
    }
  }
  // "solid" starts ASCII files and, wrongly, the header of some binary ones: a NUL byte
  // in the first kilobyte tells binary apart.
  const auto probe = b.subspan(0, std::min<std::size_t>(b.size(), 1024));
  const bool has_nul = std::find(probe.begin(), probe.end(), std::uint8_t{0}) != probe.end();
  if (starts_with_solid(b) && !has_nul) return AsciiParser(b, name, budget).parse();
  if (b.size() < kHeader) {
    throw InputError(nm + ": " + std::to_string(b.size()) +
                     " bytes is too short for a binary STL (84-byte header) and the file does "
                     "not start with 'solid' (ASCII STL)");
  }
  const std::uint32_t count = read_u32(b.data() + 80);
  const std::uint64_t held = (b.size() - kHeader) / kFacetBytes;
  throw InputError(nm + ": binary STL header declares " + std::to_string(count) + " triangles (" +
                   std::to_string(kHeader + std::uint64_t{count} * kFacetBytes) +
                   " bytes) but the file has " + std::to_string(b.size()) + " bytes (room for " +
                   std::to_string(held) +
                   " triangles): the file is truncated or its triangle count is wrong; "
                   "re-export it");
}

}  // namespace pickplan::geometry::detail
