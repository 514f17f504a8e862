# The sprawl CLI: the only place that joins the physics to doe/ and optimize/.
# Every apps/*.cpp except the entry point sprawl.cpp goes into the library sprawl_app, which the
# `sprawl` executable and the Python module (python/) both link, so they run the same code.
# New verbs (apps/<name>_command.cpp) land in it through the glob; link their dependencies to
# sprawl_app (not to sprawl) so the Python module gets them too.
file(GLOB SPRAWL_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM SPRAWL_APP_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/sprawl.cpp)
list(FILTER SPRAWL_APP_SOURCES EXCLUDE REGEX "/(view|plot)\\.cpp$")  # in sprawl_view, sprawl_plot below

# sprawl plot: the figure builder (gnuplot scripts) as a library the tests link; reads results
# tables with doe's reader.
add_library(sprawl_plot STATIC plot.cpp)
target_link_libraries(sprawl_plot PUBLIC sprawl_doe sprawl_core PRIVATE sprawl_warnings)

# sprawl view (docs/viewer.md): the page builder as a library the tests link, with the HTML
# templates of apps/web/ compiled in and the default three.js path found here.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/web/viewer.html SPRAWL_VIEWER_HTML)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/web/study.html SPRAWL_STUDY_HTML)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS web/viewer.html web/study.html)
configure_file(web/web_templates.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/apps/web_templates.h @ONLY)
find_file(SPRAWL_THREE_JS_DEFAULT three.min.js PATHS /usr/share/javascript/three NO_DEFAULT_PATH)
if(NOT SPRAWL_THREE_JS_DEFAULT)
  message(STATUS "three.min.js not found (apt-get install libjs-three); sprawl view needs SPRAWL_THREE_JS")
  set(_three_js /usr/share/javascript/three/three.min.js)
else()
  set(_three_js ${SPRAWL_THREE_JS_DEFAULT})
endif()
add_library(sprawl_view STATIC view.cpp)
target_include_directories(sprawl_view PUBLIC ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_compile_definitions(sprawl_view PRIVATE SPRAWL_THREE_JS_DEFAULT="${_three_js}")
target_link_libraries(sprawl_view PUBLIC sprawl_core PRIVATE sprawl_warnings)

add_library(sprawl_app STATIC ${SPRAWL_APP_SOURCES})
target_link_libraries(sprawl_app PUBLIC sprawl_physics sprawl_core sprawl_doe sprawl_optimize sprawl_identify sprawl_view sprawl_plot CLI11::CLI11
                      Threads::Threads PRIVATE sprawl_warnings)
target_compile_definitions(sprawl_app PRIVATE SPRAWL_DATA_DIR="${PROJECT_SOURCE_DIR}/data")

add_executable(sprawl sprawl.cpp)
target_link_libraries(sprawl PRIVATE sprawl_app sprawl_warnings)
if(SPRAWL_WITH_MPI)
  target_link_libraries(sprawl_app PUBLIC sprawl_mpi)  # also defines SPRAWL_WITH_MPI
endif()
