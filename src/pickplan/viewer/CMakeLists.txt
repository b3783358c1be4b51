pickplan_module(viewer
  SOURCES glb.cpp shapes.cpp view_scene.cpp grasp_record.cpp server.cpp page.cpp
  PUBLIC_DEPS pickplan::hand pickplan::collision nlohmann_json::nlohmann_json)
# Where the build puts the bundled page (viewer/CMakeLists.txt); the installed executable
# finds share/pickplan/viewer first.
target_compile_definitions(pickplan_viewer PRIVATE PICKPLAN_VIEWER_BUILD_DIR="${PICKPLAN_VIEWER_BUILD_DIR}")
