# The page `pickplan view` serves: viewer/src/main.js with three.js bundled by esbuild into
# PICKPLAN_VIEWER_BUILD_DIR/bundle.js, beside a copy of index.html. The packages come from npm
# (scripts/install-deps runs `npm ci` here); without node, npm or them the build goes on without
# the page and `pickplan view` says how to get it.
find_program(PICKPLAN_NODE node)
find_program(PICKPLAN_NPM npm)
set(esbuild "${CMAKE_CURRENT_SOURCE_DIR}/node_modules/.bin/esbuild")
set(three "${CMAKE_CURRENT_SOURCE_DIR}/node_modules/three/package.json")
set(out "${PICKPLAN_VIEWER_BUILD_DIR}")
if(EXISTS "${PICKPLAN_NODE}" AND EXISTS "${PICKPLAN_NPM}" AND EXISTS "${esbuild}" AND EXISTS "${three}")
  set(PICKPLAN_VIEWER_PAGE ON PARENT_SCOPE)
  add_custom_command(
    OUTPUT "${out}/bundle.js" "${out}/index.html"
    COMMAND "${esbuild}" "${CMAKE_CURRENT_SOURCE_DIR}/src/main.js" --bundle --minify
            --format=iife --target=es2020 --log-level=warning "--outfile=${out}/bundle.js"
    COMMAND ${CMAKE_COMMAND} -E copy "${CMAKE_CURRENT_SOURCE_DIR}/index.html" "${out}/index.html"
    DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/main.js" "${CMAKE_CURRENT_SOURCE_DIR}/index.html"
            "${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json" "${three}"
    WORKING_DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}"
    COMMENT "Bundling the viewer page (three.js, esbuild)"
    VERBATIM)
  add_custom_target(pickplan_viewer_page ALL DEPENDS "${out}/bundle.js" "${out}/index.html")
  include(GNUInstallDirs)
  install(FILES "${out}/bundle.js" "${out}/index.html"
          DESTINATION ${CMAKE_INSTALL_DATADIR}/pickplan/viewer)
else()
  set(PICKPLAN_VIEWER_PAGE OFF PARENT_SCOPE)
  message(STATUS "viewer: no page (needs node, npm and `npm ci` in viewer/: scripts/install-deps); "
                 "the build goes on without it and `pickplan view` says how to get it")
endif()
