# The sprawl CLI: CLI11 wiring over apps/api.h, and the only place that joins the physics to doe/,
# optimize/, identify/ and report/.
# Every apps/*.cpp except the entry point sprawl.cpp goes into the library sprawl_app, which the
# `sprawl` executable and the Python module (python/) both link, so they run the same code.
# New verbs (apps/<name>_command.cpp) land in it through the glob; link their dependencies to
# sprawl_app (not to sprawl) so the Python module gets them too.
file(GLOB SPRAWL_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM SPRAWL_APP_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/sprawl.cpp)

add_library(sprawl_app STATIC ${SPRAWL_APP_SOURCES})
target_link_libraries(sprawl_app PUBLIC sprawl_physics sprawl_core sprawl_doe sprawl_optimize sprawl_identify sprawl_report
                      CLI11::CLI11 Threads::Threads PRIVATE sprawl_warnings)
target_compile_definitions(sprawl_app PRIVATE SPRAWL_DATA_DIR="${PROJECT_SOURCE_DIR}/data")

add_executable(sprawl sprawl.cpp)
target_link_libraries(sprawl PRIVATE sprawl_app sprawl_warnings)
if(SPRAWL_WITH_MPI)
  target_link_libraries(sprawl_app PUBLIC sprawl_mpi)  # also defines SPRAWL_WITH_MPI
endif()
