add_library(rlc_solver STATIC
  ode.cc hybrid_step.cc tape.cc passive_gait.cc periodic_lqr.cc terrain.cc problem.cc simulator.cc gait_reference.cc)
target_include_directories(rlc_solver PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rlc_solver PUBLIC rlc_models rlc_common Threads::Threads PRIVATE rlc_warnings)
