add_library(rlc_models STATIC autodiff.cc hybrid_model.cc compass_gait.cc slip.cc registry.cc)
target_include_directories(rlc_models PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rlc_models PUBLIC rlc_common Eigen3::Eigen PRIVATE rlc_warnings)
