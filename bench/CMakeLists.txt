# Every bench_*.cpp is one Google Benchmark executable.
file(GLOB BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(src ${BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE pickplan::geometry pickplan::quality pickplan::robot pickplan::grasp pickplan::db pickplan::collision pickplan::motion pickplan::sim pickplan::pipeline tinyxml2::tinyxml2 benchmark::benchmark)
  target_compile_definitions(${name} PRIVATE
    PICKPLAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}" PICKPLAN_SHARED_DATA="${PICKPLAN_SHARED_DATA}")
endforeach()
