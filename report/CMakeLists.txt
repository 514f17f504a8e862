# report: what a person reads of the results. `sprawl plot`'s figures of the paper (plot.h), the one
# gnuplot emitter every figure goes through (plot.h: gnuplot_string, gnuplot_terminal, run_gnuplot),
# explain's residual and optimize's convergence figures (figures.h), and `sprawl view`'s HTML pages
# (view.h) with the templates of web/ compiled in. No physics and no Bullet: it reads results tables
# with doe's reader and designs and trajectories with core's.
add_library(sprawl_report STATIC plot.cpp figures.cpp view.cpp)
target_include_directories(sprawl_report PUBLIC ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(sprawl_report PUBLIC sprawl_doe sprawl_core nlohmann_json::nlohmann_json PRIVATE sprawl_warnings)

# The viewer's page templates (docs/viewer.md), read into a generated header at configure time.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/web/viewer.html SPRAWL_VIEWER_HTML)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/web/study.html SPRAWL_STUDY_HTML)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS web/viewer.html web/study.html)
configure_file(web/web_templates.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/report/web_templates.h @ONLY)
# The default three.js (Debian's libjs-three); $SPRAWL_THREE_JS overrides it at run time.
find_file(SPRAWL_THREE_JS_DEFAULT three.min.js PATHS /usr/share/javascript/three NO_DEFAULT_PATH)
if(NOT SPRAWL_THREE_JS_DEFAULT)
  message(STATUS "three.min.js not found (apt-get install libjs-three); sprawl view needs SPRAWL_THREE_JS")
  set(_three_js /usr/share/javascript/three/three.min.js)
else()
  set(_three_js ${SPRAWL_THREE_JS_DEFAULT})
endif()
target_compile_definitions(sprawl_report PRIVATE SPRAWL_THREE_JS_DEFAULT="${_three_js}")
