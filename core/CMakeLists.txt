# core: scenario, parameter paths, physics laws as free functions, trajectory, metrics.
# No Bullet here (docs/architecture.md): everything in core is testable in microseconds.
file(GLOB SPRAWL_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(sprawl_core STATIC ${SPRAWL_CORE_SOURCES})
target_include_directories(sprawl_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(sprawl_core PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json PRIVATE sprawl_warnings)
