# version.h carries the git commit of the build, refreshed at every build (not only at configure).
add_custom_target(ftcmc_version
  COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DOUT=${PROJECT_BINARY_DIR}/generated/version.h
          -DVERSION=${PROJECT_VERSION} -P ${PROJECT_SOURCE_DIR}/cmake/version.cmake
  BYPRODUCTS ${PROJECT_BINARY_DIR}/generated/version.h
  COMMENT "Stamping the git commit")

set(sundials_targets)
foreach(t arkode cvode nvecserial sunnonlinsolfixedpoint)
  if(TARGET SUNDIALS::${t}_shared)
    list(APPEND sundials_targets SUNDIALS::${t}_shared)
  elseif(TARGET SUNDIALS::${t})
    list(APPEND sundials_targets SUNDIALS::${t})
  else()
    message(FATAL_ERROR "SUNDIALS target ${t} not found")
  endif()
endforeach()

add_library(ftcmc STATIC
  model/aircraft.cpp model/state.cpp model/plant.cpp model/icing.cpp model/atmosphere.cpp
  model/actuators.cpp
  sim/sundials_integrator.cpp sim/open_loop.cpp sim/closed_loop.cpp sim/metrics.cpp sim/monitor.cpp
  faults/faults.cpp sensors/sensors.cpp control/reference.cpp control/ndi.cpp control/rbf.cpp
  observer/ndo.cpp observer/ndo_design.cpp io/scenario_file.cpp
  campaign/distributions.cpp campaign/design.cpp campaign/spec.cpp io/campaign_file.cpp
  campaign/record.cpp campaign/stats.cpp io/journal.cpp io/campaign_output.cpp campaign/runner.cpp campaign/replay.cpp io/run_output.cpp perf/bench.cpp
  trim/trim.cpp solvers/nlopt_minimize.cpp
  io/ini.cpp io/paths.cpp io/aircraft_file.cpp io/hdf5_file.cpp io/timeseries_io.cpp)
add_library(ftcmc::ftcmc ALIAS ftcmc)
add_dependencies(ftcmc ftcmc_version)
target_include_directories(ftcmc PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
  $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/generated>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/ftcmc>)
target_link_libraries(ftcmc PUBLIC Eigen3::Eigen OpenMP::OpenMP_CXX
  PRIVATE ${sundials_targets} NLopt::nlopt hdf5::hdf5 Boost::program_options)
target_compile_definitions(ftcmc PUBLIC EIGEN_MPL2_ONLY)
string(TOUPPER "${CMAKE_BUILD_TYPE}" _bt)
set_source_files_properties(perf/bench.cpp PROPERTIES COMPILE_DEFINITIONS
  "FTCMC_BUILD_TYPE=\"${CMAKE_BUILD_TYPE}\";FTCMC_CXX_FLAGS=\"${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${_bt}}\"")

add_executable(ftcmc_cli cli/main.cpp cli/commands.cpp cli/options.cpp cli/cmd_plant.cpp cli/cmd_campaign.cpp)
set_target_properties(ftcmc_cli PROPERTIES OUTPUT_NAME ftcmc)
target_link_libraries(ftcmc_cli PRIVATE ftcmc Boost::program_options)
add_dependencies(ftcmc_cli ftcmc_data)

install(TARGETS ftcmc EXPORT ftcmcTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS ftcmc_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ./ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/ftcmc FILES_MATCHING PATTERN "*.h")
install(FILES ${PROJECT_BINARY_DIR}/generated/version.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/ftcmc)
