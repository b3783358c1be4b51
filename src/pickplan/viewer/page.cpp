#include "pickplan/viewer/page.hpp"

#include <cstdlib>
#include <fstream>
#include <sstream>

#include "pickplan/core/error.hpp"
#include "pickplan/viewer/glb.hpp"

#ifndef PICKPLAN_VIEWER_BUILD_DIR
#define PICKPLAN_VIEWER_BUILD_DIR ""
#endif

namespace pickplan::viewer {

namespace fs = std::filesystem;

namespace {

bool holds_page(const fs::path& dir) {
  std::error_code ec;
  return !dir.empty() && fs::is_regular_file(dir / "index.html", ec) &&
         fs::is_regular_file(dir / "bundle.js", ec);
}

std::string read_text(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::ostringstream s;
  s << f.rdbuf();
  if (!f) throw InputError(p.string() + ": cannot read the viewer's page file");
  return s.str();
}

std::string replaced(std::string text, const std::string& marker, const std::string& with) {
  const auto at = text.find(marker);
  if (at == std::string::npos)
    throw InputError("the viewer's index.html lacks " + marker +
                     "; rebuild the viewer (cmake --build --preset release)");
  return text.replace(at, marker.size(), with);
}

std::string html_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '&':
        out += "&amp;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

// A script's text inside <script>: "</script" would end it early.
std::string script_safe(std::string s) {
  for (std::size_t at = 0; (at = s.find("</script", at)) != std::string::npos; at += 2)
    s.replace(at, 2, "<\\/");
  return s;
}

}  // namespace

fs::path find_page_dir() {
  std::error_code ec;
  if (const char* env = std::getenv("PICKPLAN_VIEWER_DIR"); env != nullptr && *env != '\0')
    return holds_page(env) ? fs::path(env) : fs::path();
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path installed = exe.parent_path().parent_path() / "share" / "pickplan" / "viewer";
    if (holds_page(installed)) return installed;
  }
  return holds_page(PICKPLAN_VIEWER_BUILD_DIR) ? fs::path(PICKPLAN_VIEWER_BUILD_DIR) : fs::path();
}

PageAssets load_page_assets() {
  const fs::path dir = find_page_dir();
  if (dir.empty())
    throw InputError(
        "the viewer's page (index.html + bundle.js) is not built: install node and npm and the "
        "page's packages (scripts/install-deps runs `npm ci` in viewer/), then configure and "
        "build again (cmake --preset release && cmake --build --preset release); or point "
        "PICKPLAN_VIEWER_DIR at a folder holding a built page");
  return {dir, read_text(dir / "index.html"), read_text(dir / "bundle.js")};
}

std::string served_page(const PageAssets& a, const std::string& title) {
  std::string page = replaced(a.html, "<!--PICKPLAN_TITLE-->", html_escape(title));
  page = replaced(page, "<!--PICKPLAN_DATA-->", "");
  return replaced(page, "<!--PICKPLAN_SCRIPT-->", "<script src=\"bundle.js\"></script>");
}

std::string export_page(const PageAssets& a, const std::string& title, const std::string& glb) {
  std::string page = replaced(a.html, "<!--PICKPLAN_TITLE-->", html_escape(title));
  page = replaced(
      page, "<!--PICKPLAN_DATA-->",
      "<script id=\"pickplan-glb\" type=\"application/octet-stream\">" + base64(glb) + "</script>");
  return replaced(page, "<!--PICKPLAN_SCRIPT-->", "<script>" + script_safe(a.script) + "</script>");
}

void export_view(const fs::path& dir, const PageAssets& assets, const std::string& title,
                 const std::string& glb) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir))
    throw InputError("--export " + dir.string() + ": cannot create the folder (" + ec.message() +
                     ")");
  for (const auto& [name, body] :
       {std::pair<std::string, std::string>{"index.html", export_page(assets, title, glb)},
        {"scene.glb", glb}}) {
    std::ofstream f(dir / name, std::ios::binary | std::ios::trunc);
    f << body;
    f.close();
    if (!f) throw InputError("--export " + (dir / name).string() + ": cannot write the file");
  }
}

}  // namespace pickplan::viewer
