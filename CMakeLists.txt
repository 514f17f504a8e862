cmake_minimum_required(VERSION 3.25)
project(sprawl_sim VERSION 0.1.0 LANGUAGES CXX)

# Release by default: the simulator's hot path is the product.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# Every static library is linked into the Python extension module (a shared object) too.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

option(SPRAWL_BUILD_TESTS "Build the GoogleTest suite" ON)
option(SPRAWL_BUILD_BENCH "Build the benchmarks in bench/" ON)
option(SPRAWL_BUILD_PYTHON "Build the Python module (import sprawl) when pybind11 and Python 3 are found" ON)
option(SPRAWL_FUZZ "Build the libFuzzer targets of the readers in fuzz/ (clang; scripts/fuzz.sh)" OFF)
option(SPRAWL_WITH_MPI "Spread DOE runs and optimizer evaluations over MPI ranks (Open MPI; mpi/)" OFF)

# All dependencies come from Debian packages (scripts/install_deps.sh).
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(NLopt REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
# SUNDIALS 6 (Debian's libsundials-dev 6.4.1): CVODE's BDF integrator behind
# simulation.integrator = "cvode_bdf" (physics_bullet/cvode_bdf.cpp, docs/timestep.md).
find_package(SUNDIALS 6 REQUIRED COMPONENTS cvode nvecserial sunmatrixdense sunlinsoldense)
if(SPRAWL_WITH_MPI)
  find_package(MPI REQUIRED COMPONENTS CXX)
endif()

# Bullet in double precision only: the float64 config sets -DBT_USE_DOUBLE_PRECISION
# and names the *-float64 libraries. Mixing float headers with float64 libraries breaks
# the ABI (btScalar changes size), so refuse anything else.
find_package(Bullet REQUIRED CONFIGS BulletConfig-float64.cmake)
if(NOT BULLET_DEFINITIONS MATCHES "BT_USE_DOUBLE_PRECISION")
  message(FATAL_ERROR "Bullet must be the double-precision build (BulletConfig-float64.cmake); "
                      "BULLET_DEFINITIONS='${BULLET_DEFINITIONS}' lacks BT_USE_DOUBLE_PRECISION")
endif()
# The Debian config gives paths relative to BULLET_ROOT_DIR. Its BULLET_LIBRARIES also names
# libraries this project does not use (Bullet3Common, BulletInverseDynamics from
# libbullet-extras-dev, BulletSoftBody): link only the three we include headers of, so that
# libbullet-dev alone builds it. A library missing here is a configure error that names it.
set(_bullet_inc "${BULLET_ROOT_DIR}/${BULLET_INCLUDE_DIR}")
set(SPRAWL_BULLET_COMPONENTS LinearMath BulletCollision BulletDynamics)
set(_bullet_libs "")
foreach(_comp IN LISTS SPRAWL_BULLET_COMPONENTS)
  set(_lib "${_comp}-float64")
  if(NOT _lib IN_LIST BULLET_LIBRARIES)
    message(FATAL_ERROR "Bullet's float64 config does not list ${_lib} (BULLET_LIBRARIES='${BULLET_LIBRARIES}')")
  endif()
  find_library(_path_${_lib} NAMES ${_lib} HINTS "${BULLET_ROOT_DIR}/${BULLET_LIBRARY_DIRS}" NO_DEFAULT_PATH)
  if(NOT _path_${_lib})
    message(FATAL_ERROR "Bullet library ${_lib} not found in ${BULLET_ROOT_DIR}/${BULLET_LIBRARY_DIRS} "
                        "(Debian package libbullet-dev; run scripts/install_deps.sh)")
  endif()
  list(APPEND _bullet_libs "${_path_${_lib}}")
endforeach()
add_library(bullet_float64 INTERFACE)
target_include_directories(bullet_float64 SYSTEM INTERFACE "${_bullet_inc}")
target_compile_definitions(bullet_float64 INTERFACE BT_USE_DOUBLE_PRECISION)
target_link_libraries(bullet_float64 INTERFACE ${_bullet_libs})

add_library(sprawl_warnings INTERFACE)
target_compile_options(sprawl_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wno-unused-parameter)

# The fuzz build (scripts/fuzz.sh): everything instrumented for libFuzzer, AddressSanitizer and
# UndefinedBehaviorSanitizer; only the fuzz_* targets link libFuzzer's main.
if(SPRAWL_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "SPRAWL_FUZZ needs clang (CXX=clang++; Debian packages clang and libclang-rt-14-dev)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -g -O1)
  add_link_options(-fsanitize=address,undefined)
endif()

add_subdirectory(core)
add_subdirectory(physics_bullet)
if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/doe/CMakeLists.txt")
  add_subdirectory(doe)
endif()
if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/optimize/CMakeLists.txt")
  add_subdirectory(optimize)
endif()
add_subdirectory(identify)
add_subdirectory(report)
if(SPRAWL_WITH_MPI)
  add_subdirectory(mpi)
endif()
add_subdirectory(apps)

# The Python module (python/): optional, built only when Debian's pybind11-dev and python3-dev
# are installed. The system interpreter is preferred: Debian's numpy, pandas and pytest live there.
set(SPRAWL_PYTHON_BUILT OFF)
if(SPRAWL_BUILD_PYTHON)
  if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3)
  endif()
  find_package(Python3 COMPONENTS Interpreter Development.Module)
  if(Python3_FOUND)
    set(PYBIND11_FINDPYTHON ON)
    find_package(pybind11 CONFIG QUIET)
  endif()
  if(Python3_FOUND AND pybind11_FOUND)
    add_subdirectory(python)
    set(SPRAWL_PYTHON_BUILT ON)
  else()
    message(STATUS "sprawl: Python module not built (needs pybind11-dev and python3-dev)")
  endif()
endif()

if(SPRAWL_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()
if(SPRAWL_BUILD_BENCH)
  add_subdirectory(bench)
endif()

if(SPRAWL_FUZZ)
  add_subdirectory(fuzz)
endif()
