# The sprawl CLI: the only place that joins the physics to doe/ and optimize/.
file(GLOB SPRAWL_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(sprawl ${SPRAWL_APP_SOURCES})
target_link_libraries(sprawl PRIVATE sprawl_physics sprawl_core CLI11::CLI11 Threads::Threads sprawl_warnings)
target_link_libraries(sprawl PRIVATE sprawl_doe)
target_compile_definitions(sprawl PRIVATE SPRAWL_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
target_link_libraries(sprawl PRIVATE sprawl_optimize)
if(SPRAWL_WITH_MPI)
  target_link_libraries(sprawl PRIVATE sprawl_mpi)  # also defines SPRAWL_WITH_MPI
endif()
