# pickplan_module(NAME SOURCES... DEPS ...) defines library pickplan_NAME with alias pickplan::NAME.
function(pickplan_module name)
  cmake_parse_arguments(M "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(pickplan_${name} ${M_SOURCES})
  add_library(pickplan::${name} ALIAS pickplan_${name})
  target_include_directories(pickplan_${name} PUBLIC ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(pickplan_${name} PUBLIC ${M_PUBLIC_DEPS} PRIVATE ${M_PRIVATE_DEPS})
endfunction()

# pickplan_test(NAME SOURCES... DEPS ...) defines a GoogleTest executable registered with ctest.
function(pickplan_test name)
  cmake_parse_arguments(T "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_DEPS} GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_compile_definitions(${name} PRIVATE
    PICKPLAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    PICKPLAN_SHARED_DATA="${PICKPLAN_SHARED_DATA}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endfunction()
