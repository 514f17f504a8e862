# Benchmarks and studies that report rates, ratios and tables; none of them is a test.
add_executable(sprawl_bench bench_simulate.cpp)
target_link_libraries(sprawl_bench PRIVATE sprawl_physics sprawl_core sprawl_warnings)
add_executable(sprawl_timestep_study timestep_study.cpp)
target_link_libraries(sprawl_timestep_study PRIVATE sprawl_physics sprawl_core Threads::Threads sprawl_warnings)
