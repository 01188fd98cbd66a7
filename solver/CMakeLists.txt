add_library(rlc_solver STATIC
  ode.cc hybrid_step.cc tape.cc passive_gait.cc periodic_lqr.cc terrain.cc problem.cc simulator.cc gait_reference.cc
  nlp.cc ipopt_solver.cc second_order.cc ipopt_options.cc collocation_point.cc collocation.cc step_blocks.cc cost_blocks.cc
  cycle_layout.cc transcription.cc nominal_gait.cc initial_guess.cc robust_cycle.cc verification.cc
  result.cc deadbeat.cc reference_law.cc analysis.cc run.cc export.cc)
# second_order.cc calls MUMPS (dmumps_c.h) directly: the sequential MUMPS that Ipopt's pkg-config
# flags link (-ldmumps_seq), so that there is one MUMPS in the process and nothing more to find.
target_link_libraries(rlc_solver PUBLIC rlc_models rlc_common Threads::Threads PkgConfig::IPOPT
                                 PRIVATE $<BUILD_INTERFACE:rlc_warnings>)
