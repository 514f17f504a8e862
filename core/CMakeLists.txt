# core: scenario, parameter paths, physics laws as free functions, trajectory, metrics.
# No Bullet here (docs/architecture.md): everything in core is testable in microseconds.
# json_io (the one JSON file loader with the input limits, docs/input_limits.md) is its own small
# library: the DOE engine reads its files through it without depending on the rest of core.
add_library(sprawl_json_io STATIC ${CMAKE_CURRENT_SOURCE_DIR}/json_io.cpp)
target_include_directories(sprawl_json_io PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(sprawl_json_io PUBLIC nlohmann_json::nlohmann_json PRIVATE sprawl_warnings)

file(GLOB SPRAWL_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM SPRAWL_CORE_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/json_io.cpp)
add_library(sprawl_core STATIC ${SPRAWL_CORE_SOURCES})
target_include_directories(sprawl_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(sprawl_core PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json sprawl_json_io PRIVATE sprawl_warnings)
