add_library(rlc_models STATIC autodiff.cc hybrid_model.cc compass_gait.cc slip.cc registry.cc)
target_link_libraries(rlc_models PUBLIC rlc_common Eigen3::Eigen PRIVATE $<BUILD_INTERFACE:rlc_warnings>)
