#pragma once
// The viewer's page: the bundled script and HTML template that the build makes from viewer/
// (three.js + the page's code, bundled by esbuild), found at run time, and the two pages made
// from them: the served one (fetches scene.glb) and the stand-alone export (script and GLB
// inlined, for file:// URLs).
#include <filesystem>
#include <string>

namespace pickplan::viewer {

struct PageAssets {
  std::filesystem::path dir;  ///< where they were found
  std::string html;           ///< the template (viewer/index.html)
  std::string script;         ///< the bundle (bundle.js)
};

/// The folder of the built page: $PICKPLAN_VIEWER_DIR when set, else share/pickplan/viewer
/// beside the installed executable, else the build tree's viewer/ (set at build time). Empty
/// when none holds index.html and bundle.js.
std::filesystem::path find_page_dir();
/// Reads the page's files; InputError saying how to build them when they are missing.
PageAssets load_page_assets();

/// The page `pickplan view` serves: the template loading bundle.js and scene.glb beside it.
std::string served_page(const PageAssets& assets, const std::string& title);
/// The stand-alone page: the bundle and the GLB (base64) inside the HTML.
std::string export_page(const PageAssets& assets, const std::string& title, const std::string& glb);

/// Writes DIR/index.html (the stand-alone page) and DIR/scene.glb, creating DIR. InputError
/// when it cannot.
void export_view(const std::filesystem::path& dir, const PageAssets& assets,
                 const std::string& title, const std::string& glb);

}  // namespace pickplan::viewer
