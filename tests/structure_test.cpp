// The layering rules of docs/ARCHITECTURE.md checked on the source tree: a module's detail/
// headers are its own (no other module, nor the CLI, benchmarks or integration tests, includes
// them), no source file grows past 1,000 lines, no function in src/ past 100 lines unless it
// is a hot kernel that says so, and no thread_local but in a hot kernel that says so.
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

const fs::path kRoot = PICKPLAN_SOURCE_DIR;
const fs::path kSrc = kRoot / "src" / "pickplan";

std::vector<fs::path> sources(const fs::path& root = kSrc) {
  std::vector<fs::path> out;
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    const auto ext = e.path().extension();
    if (e.is_regular_file() && (ext == ".cpp" || ext == ".hpp")) out.push_back(e.path());
  }
  return out;
}

// The module a source file belongs to: the first folder under src/pickplan.
std::string module_of(const fs::path& p) { return fs::relative(p, kSrc).begin()->string(); }

// The module whose detail/ header `line` includes ("" when it includes none).
std::string included_detail_module(const std::string& line) {
  const std::string prefix = "#include \"pickplan/";
  const auto at = line.find(prefix);
  if (at == std::string::npos || line.find_first_not_of(" \t") != at) return "";
  const auto start = at + prefix.size();
  const auto slash = line.find('/', start);
  if (slash == std::string::npos || line.compare(slash, 8, "/detail/") != 0) return "";
  return line.substr(start, slash - start);
}

TEST(Structure, NoModuleIncludesAnotherModulesDetailHeaders) {
  EXPECT_EQ(included_detail_module("#include \"pickplan/hand/detail/distance.hpp\""), "hand");
  EXPECT_EQ(included_detail_module("#include \"pickplan/hand/distance.hpp\""), "");
  EXPECT_EQ(included_detail_module("// #include \"pickplan/hand/detail/x.hpp\""), "");
  std::vector<fs::path> files;
  for (const char* dir : {"src", "apps", "bench", "tests"}) {
    for (auto& f : sources(kRoot / dir)) files.push_back(std::move(f));
  }
  ASSERT_GT(files.size(), 50u) << "source tree not found at " << kRoot;
  std::string offenders;
  for (const auto& f : files) {
    std::ifstream in(f);
    std::string line;
    int n = 0;
    const bool in_src = fs::relative(f, kSrc).begin()->string() != "..";
    while (std::getline(in, line)) {
      ++n;
      const std::string module = included_detail_module(line);
      if (!module.empty() && (!in_src || module != module_of(f)))
        offenders += fs::relative(f, kRoot).string() + ":" + std::to_string(n) + " " + line + "\n";
    }
  }
  EXPECT_TRUE(offenders.empty()) << offenders;
}

TEST(Structure, NoSourceFileOverAThousandLines) {
  std::string offenders;
  std::size_t files = 0;
  for (const char* dir : {"src", "apps", "tests", "bench"}) {
    for (const auto& f : sources(kRoot / dir)) {
      std::ifstream in(f);
      std::size_t lines = 0;
      for (std::string line; std::getline(in, line);) ++lines;
      ++files;
      if (lines > 1000)
        offenders += fs::relative(f, kRoot).string() + ": " + std::to_string(lines) + " lines\n";
    }
  }
  EXPECT_GT(files, 100u);
  EXPECT_TRUE(offenders.empty()) << offenders;
}

}  // namespace

namespace {

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The text with comments, string and character literals and preprocessor lines blanked out
// (newlines kept, so offsets keep their line numbers).
std::string code_only(const std::string& s) {
  std::string out = s;
  const std::size_t n = s.size();
  auto blank = [&](std::size_t from, std::size_t to) {
    for (std::size_t k = from; k < to && k < n; ++k)
      if (out[k] != '\n') out[k] = ' ';
  };
  bool line_start = true;
  for (std::size_t i = 0; i < n;) {
    const char c = s[i];
    if (line_start && c == '#') {  // a preprocessor line (with its continuations)
      std::size_t j = i;
      while (j < n && !(s[j] == '\n' && s[j - 1] != '\\')) ++j;
      blank(i, j);
      i = j;
      continue;
    }
    if (c != ' ' && c != '\t') line_start = c == '\n';
    if (s.compare(i, 2, "//") == 0) {
      const std::size_t j = std::min(s.find('\n', i), n);
      blank(i, j);
      i = j;
    } else if (s.compare(i, 2, "/*") == 0) {
      const std::size_t j = std::min(s.find("*/", i + 2), n - 2) + 2;
      blank(i, j);
      i = j;
    } else if (s.compare(i, 2, "R\"") == 0 && (i == 0 || !std::isalnum(s[i - 1]))) {
      const std::size_t open = s.find('(', i);
      const std::string delim = ")" + s.substr(i + 2, open - i - 2) + "\"";
      const std::size_t j = std::min(s.find(delim, open), n) + delim.size();
      blank(i, j);
      i = j;
    } else if (c == '"' || (c == '\'' && !(i > 0 && std::isxdigit(s[i - 1])))) {
      std::size_t j = i + 1;
      while (j < n && s[j] != c) j += s[j] == '\\' ? 2 : 1;
      blank(i + 1, j);
      i = j + 1;
    } else {
      ++i;
    }
  }
  return out;
}

struct FunctionSpan {
  std::string name;
  int first_line = 0, lines = 0;
};

// The name of the function whose head ends at `head` (the code before its body's brace): the
// identifier before the first top-level parenthesis of the head's last declaration.
std::string function_name(const std::string& head) {
  const std::size_t from = head.find_last_of(";{}") == std::string::npos
                               ? 0
                               : head.find_last_of(";{}") + 1;
  const std::size_t paren = head.find('(', from);
  if (paren == std::string::npos) return "?";
  std::size_t end = paren;
  while (end > from && std::isspace(static_cast<unsigned char>(head[end - 1]))) --end;
  std::size_t begin = end;
  while (begin > from && (std::isalnum(static_cast<unsigned char>(head[begin - 1])) ||
                          head[begin - 1] == '_' || head[begin - 1] == ':' ||
                          head[begin - 1] == '~'))
    --begin;
  const std::string name = head.substr(begin, end - begin);
  return name.empty() ? "lambda" : name.substr(name.rfind(':') == std::string::npos
                                                    ? 0
                                                    : name.rfind(':') + 1);
}

// The outermost function bodies of a source text: a brace that follows a closing parenthesis
// (and qualifiers such as const, override, noexcept) outside any other function's body and not
// after if / for / while / switch / catch.
std::vector<FunctionSpan> functions(const std::string& text) {
  const std::string code = code_only(text);
  std::vector<FunctionSpan> out;
  struct Open {
    bool function;
    int line;
    std::string name;
  };
  std::vector<Open> stack;
  int line = 1;
  auto in_function = [&] {
    return std::any_of(stack.begin(), stack.end(), [](const Open& o) { return o.function; });
  };
  for (std::size_t i = 0; i < code.size(); ++i) {
    const char c = code[i];
    if (c == '\n') {
      ++line;
    } else if (c == '{') {
      bool function = false;
      std::string name;
      if (!in_function()) {
        std::size_t k = i;
        auto skip_space = [&] {
          while (k > 0 && std::isspace(static_cast<unsigned char>(code[k - 1]))) --k;
        };
        skip_space();
        // Trailing qualifiers.
        for (bool again = true; again;) {
          again = false;
          for (const char* q : {"const", "override", "noexcept", "final", "mutable"}) {
            const std::size_t len = std::char_traits<char>::length(q);
            if (k >= len && code.compare(k - len, len, q) == 0 &&
                (k == len || !std::isalnum(static_cast<unsigned char>(code[k - len - 1])))) {
              k -= len;
              skip_space();
              again = true;
            }
          }
        }
        if (k > 0 && code[k - 1] == ')') {
          // The matching parenthesis, then the word before it.
          int depth = 0;
          std::size_t p = k - 1;
          for (;; --p) {
            if (code[p] == ')') ++depth;
            if (code[p] == '(' && --depth == 0) break;
            if (p == 0) break;
          }
          std::size_t w = p;
          while (w > 0 && std::isspace(static_cast<unsigned char>(code[w - 1]))) --w;
          std::size_t wb = w;
          while (wb > 0 && (std::isalnum(static_cast<unsigned char>(code[wb - 1])) ||
                            code[wb - 1] == '_'))
            --wb;
          const std::string word = code.substr(wb, w - wb);
          function = word != "if" && word != "for" && word != "while" && word != "switch" &&
                     word != "catch";
          if (function) name = function_name(code.substr(0, k));
        }
      }
      stack.push_back({function, line, name});
    } else if (c == '}' && !stack.empty()) {
      const Open o = stack.back();
      stack.pop_back();
      if (o.function) out.push_back({o.name, o.line, line - o.line + 1});
    }
  }
  return out;
}

// Lines [from, to] of `text` (1-based, clamped).
std::string lines_of(const std::string& text, int from, int to) {
  std::string out;
  int line = 1;
  for (char c : text) {
    if (line >= from && line <= to) out += c;
    if (c == '\n' && ++line > to) break;
  }
  return out;
}

bool says_hot_kernel(const std::string& comment) {
  std::string lower = comment;
  for (char& ch : lower) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return lower.find("hot kernel") != std::string::npos;
}

std::vector<fs::path> library_sources() {
  std::vector<fs::path> out;
  for (const auto& f : sources()) {
    const std::string rel = fs::relative(f, kSrc).string();
    if (rel.find("/test/") == std::string::npos) out.push_back(f);
  }
  std::sort(out.begin(), out.end());
  return out;
}

constexpr int kMaxFunctionLines = 100;

// Functions over the limit that are not hot kernels and still wait to be split into named
// pieces (path relative to src/pickplan, then the function's name). The list only shrinks: a
// function split below the limit must leave it (StaleEntriesFail below).
const std::set<std::string> kNotYetSplit = {};

}  // namespace

TEST(Structure, FunctionScannerFindsBodiesAndTheirLengths) {
  const std::string src =
      "// f() { in a comment }\n"
      "int f(int a) const {\n"
      "  if (a) {\n"
      "    auto g = [](int b) { return b; };\n"
      "  }\n"
      "  const char* s = \"{\";\n"
      "  return 0;\n"
      "}\n"
      "struct S {\n"
      "  S() : x_(1) {}\n"
      "  int x_;\n"
      "};\n"
      "#define M {\n";
  const auto fs = functions(src);
  ASSERT_EQ(fs.size(), 2u);
  EXPECT_EQ(fs[0].name, "f");
  EXPECT_EQ(fs[0].first_line, 2);
  EXPECT_EQ(fs[0].lines, 7);
  EXPECT_EQ(fs[1].name, "S");
  EXPECT_EQ(fs[1].lines, 1);
}

// No function in src/ over kMaxFunctionLines lines unless a comment at it (above its body's
// opening brace, or in its first lines) says it is a hot kernel and why; the ones still to be
// split are listed in kNotYetSplit. The test prints every long function it finds.
TEST(Structure, NoLongFunctionButMeasuredHotKernels) {
  std::string offenders, listing;
  std::set<std::string> seen_long;
  std::size_t scanned = 0;
  for (const auto& f : library_sources()) {
    const std::string text = read_text(f);
    const std::string rel = fs::relative(f, kSrc).string();
    for (const auto& fn : functions(text)) {
      ++scanned;
      if (fn.lines <= kMaxFunctionLines) continue;
      const std::string key = rel + ":" + fn.name;
      const bool hot = says_hot_kernel(lines_of(text, fn.first_line - 20, fn.first_line + 3));
      listing += "  " + key + " (line " + std::to_string(fn.first_line) + "): " +
                 std::to_string(fn.lines) + " lines" + (hot ? ", hot kernel" : "") + "\n";
      if (hot) continue;
      seen_long.insert(key);
      if (kNotYetSplit.count(key) == 0) offenders += "  " + key + "\n";
    }
  }
  EXPECT_GT(scanned, 500u);
  std::printf("functions over %d lines:\n%s", kMaxFunctionLines, listing.c_str());
  EXPECT_TRUE(offenders.empty())
      << "functions over " << kMaxFunctionLines
      << " lines (split them into named pieces, or mark a measured hot kernel with a comment "
         "saying why):\n"
      << offenders;
  std::string stale;
  for (const auto& key : kNotYetSplit)
    if (seen_long.count(key) == 0) stale += "  " + key + "\n";
  EXPECT_TRUE(stale.empty()) << "kNotYetSplit entries that are short now (remove them):\n"
                             << stale;
}

// Scratch memory is passed explicitly (DESIGN.md, habit 1): a thread_local in src/ is allowed
// only in a hot kernel, with the reason on its line ("hot kernel (bench_...)": the benchmark
// that measured it), or for a per-thread value that is not scratch ("not scratch").
TEST(Structure, ThreadLocalOnlyInHotKernelsSayingWhy) {
  std::string offenders;
  int found = 0;
  for (const auto& f : library_sources()) {
    const std::string text = read_text(f);
    const std::string code = code_only(text);
    std::istringstream code_lines(code), text_lines(text);
    std::string c, t;
    int n = 0;
    while (std::getline(code_lines, c) && std::getline(text_lines, t)) {
      ++n;
      if (c.find("thread_local") == std::string::npos) continue;
      ++found;
      const std::size_t comment = t.find("//");
      const std::string why = comment == std::string::npos ? "" : t.substr(comment);
      const bool hot = why.find("hot kernel (bench_") != std::string::npos;
      if (!hot && why.find("not scratch") == std::string::npos)
        offenders += fs::relative(f, kSrc).string() + ":" + std::to_string(n) + " " + t + "\n";
    }
  }
  EXPECT_GT(found, 0);  // the scan sees them (the hot kernels' buffers)
  EXPECT_TRUE(offenders.empty()) << offenders;
}
