# mpi: DOE runs and optimizer evaluations spread over MPI ranks (only with SPRAWL_WITH_MPI).
# The one folder that includes <mpi.h>: doe/ and optimize/ stay pure (doe/executor.h is the seam).
add_library(sprawl_mpi STATIC pool.cpp distributed.cpp)
target_include_directories(sprawl_mpi PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(sprawl_mpi
  PUBLIC sprawl_doe sprawl_optimize MPI::MPI_CXX Threads::Threads
  PRIVATE sprawl_warnings)
target_compile_definitions(sprawl_mpi PUBLIC SPRAWL_WITH_MPI)
