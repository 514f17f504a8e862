# identify: fitting the model to measured data. Calibration as a verb of the engine (sprawl
# calibrate, docs/calibration.md stage 4: the joint cost J, the Latin hypercube per model variant,
# the bounded Nelder-Mead refinement and the run journal) and the explain workflow (explain.h:
# residuals, candidate fits, BIC, held-out gain, detection limits). No physics here: the CLI
# passes the simulator as a doe::Evaluator or a summary function.
file(GLOB SPRAWL_IDENTIFY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(sprawl_identify STATIC ${SPRAWL_IDENTIFY_SOURCES})
target_include_directories(sprawl_identify PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(sprawl_identify
  PUBLIC sprawl_doe sprawl_core sprawl_json_io nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE NLopt::nlopt Eigen3::Eigen sprawl_warnings)
