add_library(rlc_solver STATIC
  ode.cc hybrid_step.cc tape.cc passive_gait.cc periodic_lqr.cc terrain.cc problem.cc simulator.cc gait_reference.cc
  nlp.cc ipopt_solver.cc ipopt_options.cc lifted_model.cc collocation.cc robust_cycle.cc verification.cc
  result.cc deadbeat.cc analysis.cc)
target_include_directories(rlc_solver PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rlc_solver PUBLIC rlc_models rlc_common Threads::Threads PkgConfig::IPOPT PRIVATE rlc_warnings)
