# The viewer in Chromium (headless, through playwright-core): ctest View* tests. Without the
# built page, node or Chromium they are skipped, except under CI=true, where they fail.
find_program(PICKPLAN_CHROMIUM chromium)
set(script "${CMAKE_CURRENT_SOURCE_DIR}/view_browser.mjs")
set(work "${CMAKE_BINARY_DIR}/viewer-test")
set(playwright "${PROJECT_SOURCE_DIR}/viewer/node_modules/playwright-core/package.json")
set(cases plan-grasps grasps export robot-table robot-mbm)
set(names PlanGrasps Grasps Export RobotTable RobotMbm)
foreach(c n IN ZIP_LISTS cases names)
  if(PICKPLAN_VIEWER_PAGE AND PICKPLAN_CHROMIUM AND EXISTS "${playwright}")
    add_test(NAME ViewBrowser.${n} COMMAND ${PICKPLAN_NODE} "${script}" ${c})
    set_tests_properties(ViewBrowser.${n} PROPERTIES
      ENVIRONMENT "PICKPLAN_CLI=$<TARGET_FILE:pickplan>;PICKPLAN_SOURCE_DIR=${PROJECT_SOURCE_DIR};PICKPLAN_SHARED_DATA=${PICKPLAN_SHARED_DATA};VIEW_TEST_DIR=${work};CHROMIUM=${PICKPLAN_CHROMIUM}"
      SKIP_RETURN_CODE 77 TIMEOUT 120)
  else()
    set(why "needs node, npm, `npm ci` in viewer/ and chromium (scripts/install-deps), then a fresh configure")
    add_test(NAME ViewBrowser.${n} COMMAND sh -c
      "if [ \"$CI\" = true ]; then echo 'CI=true but the viewer cannot be tested: ${why}'; exit 1; fi; echo 'skipped: ${why}'; exit 77")
    set_tests_properties(ViewBrowser.${n} PROPERTIES SKIP_RETURN_CODE 77)
  endif()
endforeach()
# The grasps every page test shows are planned once.
set_tests_properties(ViewBrowser.PlanGrasps PROPERTIES FIXTURES_SETUP view_grasps)
set_tests_properties(ViewBrowser.Grasps ViewBrowser.Export PROPERTIES FIXTURES_REQUIRED view_grasps)
