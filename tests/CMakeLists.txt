# One GoogleTest executable per source folder; test files mirror the sources
# (tests/core/contact_law_test.cpp tests core/laws.h, ...).
function(sprawl_test_folder name folder)
  file(GLOB _srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*_test.cpp)
  if(NOT _srcs)
    return()
  endif()
  add_executable(${name} ${_srcs})
  target_link_libraries(${name} PRIVATE ${ARGN} GTest::gtest_main GTest::gmock sprawl_warnings)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})  # "common/files.h"
  target_compile_definitions(${name} PRIVATE
    SPRAWL_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    SPRAWL_CLI="$<TARGET_FILE:sprawl>")
  add_dependencies(${name} sprawl)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

sprawl_test_folder(sprawl_core_tests core sprawl_core)
sprawl_test_folder(sprawl_physics_tests physics_bullet sprawl_physics bullet_float64)
if(TARGET sprawl_doe)
  sprawl_test_folder(sprawl_doe_tests doe sprawl_doe)
endif()
if(TARGET sprawl_optimize)
  sprawl_test_folder(sprawl_optimize_tests optimize sprawl_optimize)
endif()
if(TARGET sprawl_identify)
  sprawl_test_folder(sprawl_identify_tests identify sprawl_identify sprawl_core)
endif()
sprawl_test_folder(sprawl_report_tests report sprawl_report sprawl_core)
sprawl_test_folder(sprawl_cli_tests apps sprawl_identify sprawl_core)

# The Python module's pytest suite (tests/python/), only when the module is built. pytest's exit
# code 5 (no tests collected) fails the test like any other non-zero code.
if(SPRAWL_PYTHON_BUILT)
  add_test(NAME python_pytest
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python
           WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
  set_tests_properties(python_pytest PROPERTIES
    TIMEOUT 300
    ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;SPRAWL_CLI=$<TARGET_FILE:sprawl>;SPRAWL_SOURCE_DIR=${PROJECT_SOURCE_DIR};MPLBACKEND=Agg")
endif()

# The browser test of sprawl view (docs/viewer.md): headless Debian chromium loads the page.
find_program(SPRAWL_CHROMIUM NAMES chromium chromium-browser)
find_package(Python3 COMPONENTS Interpreter)
if(SPRAWL_CHROMIUM AND Python3_Interpreter_FOUND)
  add_test(NAME view_browser_test
           COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/browser/view_browser_test.py
                   $<TARGET_FILE:sprawl> ${SPRAWL_CHROMIUM} ${CMAKE_CURRENT_BINARY_DIR}/browser)
  set_tests_properties(view_browser_test PROPERTIES TIMEOUT 120 LABELS browser)
else()
  message(STATUS "chromium or python3 not found: view_browser_test not registered (scripts/install_deps.sh)")
endif()
if(SPRAWL_WITH_MPI)
  # mpirun the CLI on a small study: tables byte-identical to one process, resume after a rank dies.
  add_test(NAME mpi_study COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mpi/mpi_study_test.sh
           $<TARGET_FILE:sprawl> ${PROJECT_SOURCE_DIR} ${MPIEXEC_EXECUTABLE})
  set_tests_properties(mpi_study PROPERTIES TIMEOUT 900 LABELS mpi)
  # mpirun calibrate and explain on tiny inputs: result.json / the report byte-identical to one process.
  add_test(NAME mpi_calibrate COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mpi/mpi_calibrate_test.sh
           $<TARGET_FILE:sprawl> ${PROJECT_SOURCE_DIR} ${MPIEXEC_EXECUTABLE})
  set_tests_properties(mpi_calibrate PROPERTIES TIMEOUT 900 LABELS mpi)
endif()

# CI slice of the time-step validation set (docs/timestep.md, "Converged verdicts"): designs that
# meet the verdict-agreement criteria at the default step, each run at simulation.dt = 2e-4 s and at
# dt/8 by bench/verdict_agreement.py (--fresh: no journal of an earlier build is reused).
if(Python3_Interpreter_FOUND)
  add_test(NAME timestep_verdict_slice
           COMMAND Python3::Interpreter ${PROJECT_SOURCE_DIR}/bench/verdict_agreement.py --fresh
                   --sprawl $<TARGET_FILE:sprawl> --out ${CMAKE_CURRENT_BINARY_DIR}/verdict_slice --jobs 2
                   ${CMAKE_CURRENT_SOURCE_DIR}/data/verdict_slice.json)
  set_tests_properties(timestep_verdict_slice PROPERTIES TIMEOUT 120)
endif()
