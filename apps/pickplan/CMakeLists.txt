add_executable(pickplan main.cpp mesh_commands.cpp robot_commands.cpp hand_commands.cpp grasp_commands.cpp grasps_commands.cpp acm_command.cpp grasps_plan_command.cpp motion_commands.cpp sim_commands.cpp pick_commands.cpp usage_errors.cpp grasp_file.cpp stored_grasp.cpp grasps_eval_command.cpp db_commands.cpp view_command.cpp)
target_link_libraries(pickplan PRIVATE pickplan::geometry pickplan::robot pickplan::hand pickplan::grasp pickplan::db pickplan::collision pickplan::motion pickplan::sim pickplan::pipeline pickplan::viewer CLI11::CLI11 nlohmann_json::nlohmann_json)
# The viewer's page comes with the program (also under the app preset, which builds only it).
if(TARGET pickplan_viewer_page)
  add_dependencies(pickplan pickplan_viewer_page)
endif()
target_compile_definitions(pickplan PRIVATE PICKPLAN_VERSION="${PROJECT_VERSION}")

# `cmake --install build/release [--prefix P]`: P/bin/pickplan (on PATH for the default
# /usr/local) and the shipped hands, robots, scenarios and demo objects in P/share/pickplan,
# where the installed executable finds them.
include(GNUInstallDirs)
install(TARGETS pickplan RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/data/ DESTINATION ${CMAKE_INSTALL_DATADIR}/pickplan)
