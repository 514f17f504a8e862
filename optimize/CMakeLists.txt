# optimize: NLopt searches over the DOE evaluator (cache, journal, resume, constraints) and
# Floquet multipliers of a stroboscopic map. No physics here: the CLI passes the evaluator.
# Uses core (error.h) and doe's study/runner types (sprawl_doe).
file(GLOB SPRAWL_OPTIMIZE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(sprawl_optimize STATIC ${SPRAWL_OPTIMIZE_SOURCES})
target_include_directories(sprawl_optimize PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(sprawl_optimize
  PUBLIC sprawl_doe sprawl_core Eigen3::Eigen nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE NLopt::nlopt sprawl_warnings)
