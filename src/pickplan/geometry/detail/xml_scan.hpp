#pragma once
// Internal: a small, allocation-free XML tag scanner for the XML formats pickplan reads
// itself (the 3MF model) or checks before assimp reads them (COLLADA, OPC relationships).
// It finds tags, comments, processing instructions and CDATA sections; it does not expand
// entities and keeps no tree: callers track nesting from the tags.
#include <charconv>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <string_view>

namespace pickplan::geometry::detail::xml {

inline bool is_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }

/// ASCII case-insensitive equality (zip entry and OPC part names).
inline bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const auto lower = [](char c) {
      return (c >= 'A' && c <= 'Z') ? static_cast<char>(c - 'A' + 'a') : c;
    };
    if (lower(a[i]) != lower(b[i])) return false;
  }
  return true;
}

/// At most `n` characters of `s`, non-printable ones as '?', for messages.
inline std::string clip(std::string_view s, std::size_t n = 40) {
  std::string out(s.substr(0, n));
  for (auto& c : out) {
    if (static_cast<unsigned char>(c) < 32 || static_cast<unsigned char>(c) > 126) c = '?';
  }
  return s.size() > n ? out + "..." : out;
}

/// The 1-based line of offset `pos` in `text`.
inline std::size_t line_of(std::string_view text, std::size_t pos) {
  std::size_t n = 1;
  for (std::size_t i = 0; i < pos && i < text.size(); ++i) n += text[i] == '\n';
  return n;
}

inline std::string_view trim(std::string_view s) {
  while (!s.empty() && is_space(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_space(s.back())) s.remove_suffix(1);
  return s;
}

/// An index as written: a non-negative decimal integer (an optional '+', surrounding
/// whitespace); nullopt otherwise. Values beyond 64 bits saturate (they are out of range
/// either way).
inline std::optional<std::uint64_t> parse_index(std::string_view t) {
  t = trim(t);
  if (!t.empty() && t.front() == '+') t.remove_prefix(1);
  if (t.empty()) return std::nullopt;
  std::uint64_t v = 0;
  auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
  if (ec == std::errc::result_out_of_range) {
    while (ptr != t.data() + t.size() && *ptr >= '0' && *ptr <= '9') ++ptr;
    if (ptr != t.data() + t.size()) return std::nullopt;
    return std::numeric_limits<std::uint64_t>::max();
  }
  if (ec != std::errc() || ptr != t.data() + t.size()) return std::nullopt;
  return v;
}

struct Tag {
  std::string_view qname;     // the name as written, with any namespace prefix
  std::string_view name;      // local name (after any namespace prefix)
  std::string_view attrs;     // the text between the name and '>' (with a trailing '/')
  std::size_t begin = 0;      // offset of '<'
  std::size_t end = 0;        // offset just past '>'
  bool closing = false;       // </name>
  bool self_closing = false;  // <name ... />
};

/// The namespace prefix of a qualified name ("" when it has none).
inline std::string_view prefix_of(std::string_view qname) {
  const auto colon = qname.find(':');
  return colon == std::string_view::npos ? std::string_view() : qname.substr(0, colon);
}
inline std::string_view local_of(std::string_view qname) {
  const auto colon = qname.find(':');
  return colon == std::string_view::npos ? qname : qname.substr(colon + 1);
}

class XmlScanner {
 public:
  explicit XmlScanner(std::string_view text) : t_(text) {}
  /// The next start or end tag; false at the end of the text, or where a tag or comment
  /// does not end (then unterminated() is true).
  bool next(Tag& tag) {
    for (;;) {
      const std::size_t lt = t_.find('<', pos_);
      if (lt == std::string_view::npos) return false;
      if (lt + 1 < t_.size() && (t_[lt + 1] == '!' || t_[lt + 1] == '?')) {
        // The start of a comment or CDATA section cut off by the end of the text.
        const std::string_view rest = t_.substr(lt, 9);
        const auto partial = [&](std::string_view opener) {
          return rest.size() < opener.size() && opener.substr(0, rest.size()) == rest;
        };
        if (partial("<!--") || partial("<![CDATA[")) {
          unterminated_ = true;
          incomplete_at_ = lt;
          pos_ = t_.size();
          return false;
        }
        if (t_.compare(lt, 4, "<!--") == 0) {
          pos_ = skip_to(lt, 4, "-->");
        } else if (t_.compare(lt, 9, "<![CDATA[") == 0) {
          pos_ = skip_to(lt, 9, "]]>");
        } else if (t_[lt + 1] == '?') {
          pos_ = skip_to(lt, 2, "?>");
        } else {
          if (dtd_at_ == std::string_view::npos) dtd_at_ = lt;  // <!DOCTYPE, <!ENTITY, ...
          pos_ = skip_to(lt, 2, ">");
        }
        if (unterminated_) return false;
        continue;
      }
      std::size_t i = lt + 1;
      tag.closing = i < t_.size() && t_[i] == '/';
      if (tag.closing) ++i;
      const std::size_t ns = i;
      while (i < t_.size() && !is_space(t_[i]) && t_[i] != '>' && t_[i] != '/') ++i;
      tag.qname = t_.substr(ns, i - ns);
      tag.name = local_of(tag.qname);
      // Attribute values may hold '>' only when quoted.
      char quote = 0;
      std::size_t j = i;
      for (; j < t_.size(); ++j) {
        const char c = t_[j];
        if (quote != 0) {
          if (c == quote) quote = 0;
        } else if (c == '"' || c == '\'') {
          quote = c;
        } else if (c == '>') {
          break;
        }
      }
      if (j >= t_.size()) {
        unterminated_ = true;
        incomplete_at_ = lt;
        pos_ = t_.size();
        return false;
      }
      tag.attrs = t_.substr(i, j - i);
      tag.self_closing = !tag.closing && j > i && t_[j - 1] == '/';
      tag.begin = lt;
      tag.end = j + 1;
      pos_ = j + 1;
      return true;
    }
  }
  /// Text from the end of the last tag to the next '<'.
  std::string_view text() const {
    const std::size_t lt = t_.find('<', pos_);
    return t_.substr(pos_, (lt == std::string_view::npos ? t_.size() : lt) - pos_);
  }
  std::size_t pos() const { return pos_; }
  /// True when the text ended inside a tag, comment, CDATA section or processing instruction;
  /// incomplete_at() is then the offset of its '<' (for a reader that has more text to come).
  bool unterminated() const { return unterminated_; }
  std::size_t incomplete_at() const { return incomplete_at_; }
  /// Offset of the first DTD declaration (<!DOCTYPE ...>), npos when there is none.
  std::size_t dtd_at() const { return dtd_at_; }

 private:
  // Past `end`, searched from `skip` characters after the '<' at `lt`.
  std::size_t skip_to(std::size_t lt, std::size_t skip, std::string_view end) {
    const std::size_t e = t_.find(end, lt + skip);
    if (e == std::string_view::npos) {
      unterminated_ = true;
      incomplete_at_ = lt;
      return t_.size();
    }
    return e + end.size();
  }
  std::string_view t_;
  std::size_t pos_ = 0;
  std::size_t dtd_at_ = std::string_view::npos;
  std::size_t incomplete_at_ = std::string_view::npos;
  bool unterminated_ = false;
};

/// Calls fn(qname, value) for each attribute in a tag's attribute text, in order. False
/// (after the attributes before it) where the text is malformed: a name without '=', or a
/// value that is not quoted. Values are as written (entities not expanded).
template <class F>
bool for_each_attr(std::string_view a, F&& fn) {
  std::size_t i = 0;
  const std::size_t n = a.size();
  for (;;) {
    while (i < n && is_space(a[i])) ++i;
    if (i >= n) return true;
    if (a[i] == '/') {  // the end of an empty-element tag
      ++i;
      while (i < n && is_space(a[i])) ++i;
      return i >= n;
    }
    const std::size_t ns = i;
    while (i < n && a[i] != '=' && !is_space(a[i]) && a[i] != '/') ++i;
    const std::string_view name = a.substr(ns, i - ns);
    while (i < n && is_space(a[i])) ++i;
    if (name.empty() || i >= n || a[i] != '=') return false;
    ++i;
    while (i < n && is_space(a[i])) ++i;
    if (i >= n || (a[i] != '"' && a[i] != '\'')) return false;
    const char q = a[i++];
    const std::size_t ve = a.find(q, i);
    if (ve == std::string_view::npos) return false;
    fn(name, a.substr(i, ve - i));
    i = ve + 1;
  }
}

/// Value of attribute `key` (local name, any prefix) in a tag's attribute text; nullopt when
/// absent.
inline std::optional<std::string_view> attr(std::string_view attrs, std::string_view key) {
  std::optional<std::string_view> found;
  for_each_attr(attrs, [&](std::string_view name, std::string_view value) {
    if (!found && local_of(name) == key) found = value;
  });
  return found;
}

// The five predefined XML entities and character references (ASCII), for path values.
inline std::string decode_entities(std::string_view s) {
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] != '&') {
      out += s[i];
      continue;
    }
    const std::size_t semi = s.find(';', i);
    if (semi == std::string_view::npos) {
      out += s.substr(i);
      break;
    }
    const std::string_view ent = s.substr(i + 1, semi - i - 1);
    char c = 0;
    if (ent == "amp")
      c = '&';
    else if (ent == "lt")
      c = '<';
    else if (ent == "gt")
      c = '>';
    else if (ent == "quot")
      c = '"';
    else if (ent == "apos")
      c = '\'';
    else if (ent.size() > 1 && ent[0] == '#') {
      unsigned v = 0;
      const bool hex = ent[1] == 'x';
      const auto digits = ent.substr(hex ? 2 : 1);
      auto [p, ec] =
          std::from_chars(digits.data(), digits.data() + digits.size(), v, hex ? 16 : 10);
      if (ec == std::errc() && p == digits.data() + digits.size() && v > 0 && v < 128) {
        c = static_cast<char>(v);
      }
    }
    if (c == 0) {
      out += s.substr(i, semi - i + 1);
    } else {
      out += c;
    }
    i = semi;
  }
  return out;
}

/// %XX escapes (URIs in 3MF paths) decoded.
inline std::string percent_decode(std::string_view s) {
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    unsigned v = 0;
    if (s[i] == '%' && i + 2 < s.size() &&
        std::from_chars(s.data() + i + 1, s.data() + i + 3, v, 16).ptr == s.data() + i + 3) {
      out += static_cast<char>(v);
      i += 2;
    } else {
      out += s[i];
    }
  }
  return out;
}

}  // namespace pickplan::geometry::detail::xml
