# doe: factors, design generators, study spec, parallel runner with journal and resume, result
# tables, effects/ANOVA. No physics here: the CLI passes an evaluator (docs/architecture.md).
# From core: error.h and metric_unit (core/metrics.h, the one list of metric units).
find_package(Boost 1.71 REQUIRED)  # header-only Boost.Math for the F distribution
file(GLOB SPRAWL_DOE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(sprawl_doe STATIC ${SPRAWL_DOE_SOURCES})
target_include_directories(sprawl_doe PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(sprawl_doe
  PUBLIC sprawl_core nlohmann_json::nlohmann_json Threads::Threads sprawl_json_io
  PRIVATE Boost::headers sprawl_warnings)
