# physics_bullet: the only folder that includes Bullet headers.
file(GLOB SPRAWL_PHYSICS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(sprawl_physics STATIC ${SPRAWL_PHYSICS_SOURCES})
target_include_directories(sprawl_physics PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(sprawl_physics PUBLIC sprawl_core PRIVATE bullet_float64 sprawl_warnings SUNDIALS::cvode SUNDIALS::nvecserial
                                                           SUNDIALS::sunmatrixdense SUNDIALS::sunlinsoldense)
