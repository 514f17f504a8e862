# libFuzzer targets, one per reader (issue 15), built only with -DSPRAWL_FUZZ=ON and clang
# (scripts/fuzz.sh configures build-fuzz/ and runs them). The whole build then carries
# -fsanitize=fuzzer-no-link,address,undefined (the top-level CMakeLists.txt); each target links
# libFuzzer's main.
set(SPRAWL_FUZZ_TARGETS design set_value measured experiments trajectory_csv study optimizer_spec calibration_spec results)
set(_libs_design sprawl_core)
set(_libs_set_value sprawl_core)
set(_libs_measured sprawl_identify sprawl_core)
set(_libs_experiments sprawl_identify sprawl_core)
set(_libs_trajectory_csv sprawl_core)
set(_libs_study sprawl_doe sprawl_core)
set(_libs_results sprawl_doe sprawl_core)
set(_libs_optimizer_spec sprawl_optimize sprawl_doe sprawl_core)
set(_libs_calibration_spec sprawl_identify sprawl_doe sprawl_core)
foreach(t IN LISTS SPRAWL_FUZZ_TARGETS)
  add_executable(fuzz_${t} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_${t}.cpp)
  target_link_libraries(fuzz_${t} PRIVATE ${_libs_${t}})
  target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()
list(TRANSFORM SPRAWL_FUZZ_TARGETS PREPEND fuzz_ OUTPUT_VARIABLE _fuzz_all)
add_custom_target(fuzz_all DEPENDS ${_fuzz_all})
