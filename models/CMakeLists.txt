find_package(PkgConfig REQUIRED)
pkg_check_modules(URDFDOM REQUIRED IMPORTED_TARGET urdfdom)
add_library(rlc_models STATIC hybrid_model.cc compass_gait.cc slip.cc planar_robot.cc planar_robot_description.cc
  urdf_robot.cc registry.cc)
target_link_libraries(rlc_models PUBLIC rlc_common Eigen3::Eigen PRIVATE PkgConfig::URDFDOM $<BUILD_INTERFACE:rlc_warnings>)
