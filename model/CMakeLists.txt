# Interval arithmetic, ODE models and the validated integrator.
set(VNMPC_MODEL_SOURCES
  ${CMAKE_CURRENT_SOURCE_DIR}/interval.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/expression.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/ode_model.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/graph_model.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/parameter_set.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/taylor_evaluator.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/affine_taylor.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/validated_integrator.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/point_integrator.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/benchmark_problems.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/refined_hull.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/observer.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/storage_function.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/furuta_pendulum.cpp
)
set(VNMPC_MODEL_SOURCES ${VNMPC_MODEL_SOURCES} PARENT_SCOPE)
add_library(vnmpc_model STATIC ${VNMPC_MODEL_SOURCES})
add_library(vnmpc::model ALIAS vnmpc_model)
target_include_directories(vnmpc_model PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}> $<INSTALL_INTERFACE:include>)
set_target_properties(vnmpc_model PROPERTIES EXPORT_NAME model)
target_link_libraries(vnmpc_model PUBLIC Eigen3::Eigen Boost::boost nlohmann_json::nlohmann_json)
