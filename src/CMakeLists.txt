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

# One static library per layer, each linking only the layers below it; cmake/check_layers.cmake
# (run by every build) refuses an #include of a layer above, with its file and line:
#   util (headers) <- io (INI, HDF5, paths) <- solvers, model (and trim) <- control (faults, sensors,
#   control laws, observer) <- sim (closed loop, scenario files) <- stats <- campaign (defining a
#   campaign, compiling it) <- store (records, journal, the file layout, assembly, merge, summary)
#   <- run (session, runner, shards, progress) <- post (summary text, replay, sensitivity), perf,
#   search <- cli
add_custom_target(ftcmc_layers
  COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_CURRENT_SOURCE_DIR} -P ${PROJECT_SOURCE_DIR}/cmake/check_layers.cmake
  COMMENT "Checking the layering of src/")

function(ftcmc_layer name)
  cmake_parse_arguments(L "" "" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(ftcmc_${name} STATIC ${L_SOURCES})
  add_library(ftcmc::${name} ALIAS ftcmc_${name})
  add_dependencies(ftcmc_${name} ftcmc_version ftcmc_layers)
  target_include_directories(ftcmc_${name} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
    $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/generated>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/ftcmc>)
  target_link_libraries(ftcmc_${name} PUBLIC Eigen3::Eigen ${L_DEPS} PRIVATE ${L_PRIVATE_DEPS})
  target_compile_definitions(ftcmc_${name} PUBLIC EIGEN_MPL2_ONLY)
  # The headers carry inline vm:: kernels: a program built on them must not contract them into FMAs
  # either, or its copies would round otherwise than the library's lanes.
  target_compile_options(ftcmc_${name} INTERFACE -ffp-contract=off)
  install(TARGETS ftcmc_${name} EXPORT ftcmcTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
endfunction()

find_package(ZLIB REQUIRED)
# Debian's libzip-config.cmake names the zipcmp tools, which its -dev package does not install: pkg-config.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBZIP REQUIRED IMPORTED_TARGET libzip)
find_package(pugixml REQUIRED)
# libaec's SZIP interface (libaec-dev), the encoder of HDF5's own SZIP filter in Debian.
find_path(SZLIB_INCLUDE_DIR szlib.h REQUIRED)
find_library(SZ_LIBRARY NAMES sz REQUIRED)
ftcmc_layer(io SOURCES io/ini.cpp io/paths.cpp io/hdf5_file.cpp io/chunk_codec.cpp io/sha256.cpp io/zip_archive.cpp
            PRIVATE_DEPS hdf5::hdf5 Boost::program_options ZLIB::ZLIB PkgConfig::LIBZIP ${SZ_LIBRARY})
target_include_directories(ftcmc_io PRIVATE ${SZLIB_INCLUDE_DIR})
ftcmc_layer(solvers SOURCES solvers/nlopt_minimize.cpp PRIVATE_DEPS NLopt::nlopt)
# The plant's SIMD kernels: one unit per instruction set, each with its own target flags (chosen
# at run time by model::best_simd_isa; the rest of the build stays baseline x86-64).
set(ftcmc_simd_sources)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  set(ftcmc_simd_sources model/plant_batch_avx2.cpp model/plant_batch_avx512.cpp)
  set(ftcmc_law_simd_sources control/law_lanes_avx2.cpp control/law_lanes_avx512.cpp sensors/normal_block_avx2.cpp sensors/normal_block_avx512.cpp)
  set_source_files_properties(model/plant_batch_avx2.cpp control/law_lanes_avx2.cpp sensors/normal_block_avx2.cpp PROPERTIES COMPILE_OPTIONS "-mavx2")
  set_source_files_properties(model/plant_batch_avx512.cpp control/law_lanes_avx512.cpp sensors/normal_block_avx512.cpp PROPERTIES COMPILE_OPTIONS "-mavx512f")
endif()
ftcmc_layer(model SOURCES model/aircraft.cpp model/state.cpp model/plant.cpp model/icing.cpp model/atmosphere.cpp
            model/actuators.cpp model/aircraft_file.cpp model/plant_batch.cpp ${ftcmc_simd_sources} trim/trim.cpp
            DEPS ftcmc::io ftcmc::solvers)
if(ftcmc_simd_sources)
  target_compile_definitions(ftcmc_model PRIVATE FTCMC_HAVE_X86_KERNELS)
endif()
ftcmc_layer(control SOURCES faults/faults.cpp sensors/sensors.cpp sensors/normal_stream.cpp control/reference.cpp control/ndi.cpp control/rbf.cpp control/settings.cpp control/paper_law.cpp control/indi.cpp control/kernel_law.cpp control/registry.cpp
            control/fmu.cpp control/fmu_law.cpp observer/ndo_design.cpp ${ftcmc_law_simd_sources}
            DEPS ftcmc::model PRIVATE_DEPS pugixml::pugixml ${CMAKE_DL_LIBS})
if(ftcmc_law_simd_sources)
  target_compile_definitions(ftcmc_control PRIVATE FTCMC_HAVE_X86_KERNELS)
endif()
ftcmc_layer(sim SOURCES sim/sundials_integrator.cpp sim/open_loop.cpp sim/closed_loop.cpp sim/metrics.cpp sim/monitor.cpp
            sim/metric_schema.cpp sim/scenario_file.cpp sim/run_output.cpp sim/timeseries_io.cpp
            DEPS ftcmc::control PRIVATE_DEPS ${sundials_targets})
ftcmc_layer(stats SOURCES stats/stats.cpp stats/order_statistics.cpp stats/sensitivity.cpp)
ftcmc_layer(campaign SOURCES campaign/distributions.cpp campaign/design.cpp campaign/spec.cpp campaign/campaign_file.cpp campaign/model.cpp campaign/keys.cpp campaign/validity.cpp
            DEPS ftcmc::sim)
ftcmc_layer(store SOURCES store/record.cpp store/journal.cpp store/file_facts.cpp store/summary.cpp store/output.cpp store/stored.cpp
            store/merge.cpp
            DEPS ftcmc::campaign ftcmc::stats)
ftcmc_layer(run SOURCES run/session.cpp run/runner.cpp run/lockstep.cpp run/shard.cpp run/progress.cpp DEPS ftcmc::store OpenMP::OpenMP_CXX)
ftcmc_layer(post SOURCES post/summary_text.cpp post/query.cpp post/replay.cpp post/sensitivity.cpp DEPS ftcmc::run)
ftcmc_layer(perf SOURCES perf/bench.cpp DEPS ftcmc::run)
ftcmc_layer(search SOURCES search/evaluator.cpp search/falsify.cpp search/subset_simulation.cpp search/cross_entropy.cpp search/design_point.cpp search/rare.cpp
            DEPS ftcmc::run ftcmc::solvers OpenMP::OpenMP_CXX)

# The command line as a library: a program that registers its own control laws and then calls
# ftcmc::cli::run_cli is the whole ftcmc CLI with those laws in it (docs/controller.md).
ftcmc_layer(app SOURCES cli/commands.cpp cli/options.cpp cli/cmd_plant.cpp cli/cmd_campaign.cpp cli/cmd_search.cpp
            DEPS ftcmc::perf ftcmc::post ftcmc::search PRIVATE_DEPS Boost::program_options)

# The whole library, for programs and for find_package(ftcmc) consumers: ftcmc::ftcmc.
add_library(ftcmc INTERFACE)
add_library(ftcmc::ftcmc ALIAS ftcmc)
target_link_libraries(ftcmc INTERFACE ftcmc::app)
install(TARGETS ftcmc EXPORT ftcmcTargets)

string(TOUPPER "${CMAKE_BUILD_TYPE}" _bt)
set_source_files_properties(perf/bench.cpp PROPERTIES COMPILE_DEFINITIONS
  "FTCMC_BUILD_TYPE=\"${CMAKE_BUILD_TYPE}\";FTCMC_CXX_FLAGS=\"${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${_bt}}\"")

add_executable(ftcmc_cli cli/main.cpp)
set_target_properties(ftcmc_cli PROPERTIES OUTPUT_NAME ftcmc)
target_link_libraries(ftcmc_cli PRIVATE ftcmc)
add_dependencies(ftcmc_cli ftcmc_data)

install(TARGETS ftcmc_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ./ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/ftcmc FILES_MATCHING PATTERN "*.h" PATTERN "python" EXCLUDE)
install(FILES ${PROJECT_BINARY_DIR}/generated/version.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/ftcmc)

# The Python package ftcmc (src/python/ftcmc): its reader (ftcmc.files, pure Python: the analysis
# scripts use it) is installed always; its compiled module (import ftcmc's simulator, pybind11) when
# Debian's pybind11 and Python 3 headers are present. The module is left out of sanitizer and fuzz
# builds, whose runtimes a stock interpreter does not load.
# Debian's interpreter: the python3 first on PATH may be another one, without numpy and h5py.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
option(FTCMC_PYTHON "Build the Python module ftcmc (pybind11; needs pybind11-dev and python3-dev)" ON)
if(FTCMC_PYTHON AND NOT FTCMC_SANITIZE AND NOT FTCMC_FUZZ)
  find_package(Python3 3.11 COMPONENTS Interpreter Development.Module)
  find_package(pybind11 CONFIG)
else()
  find_package(Python3 3.11 COMPONENTS Interpreter)
endif()
# Where the prefix's python3 looks (Debian: PREFIX/lib/python3.X/dist-packages for /usr/local; other
# prefixes need PYTHONPATH, which the install prints).
set(FTCMC_PYTHON_INSTALL_DIR "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages" CACHE STRING
    "Where cmake --install puts the Python package ftcmc, relative to the prefix")
install(DIRECTORY python/ftcmc/ DESTINATION ${FTCMC_PYTHON_INSTALL_DIR}/ftcmc FILES_MATCHING PATTERN "*.py")
install(CODE "message(STATUS \"Python package ftcmc: \${CMAKE_INSTALL_PREFIX}/${FTCMC_PYTHON_INSTALL_DIR}/ftcmc (PYTHONPATH=\${CMAKE_INSTALL_PREFIX}/${FTCMC_PYTHON_INSTALL_DIR} if ${Python3_EXECUTABLE} does not look there)\")")
if(FTCMC_PYTHON AND NOT FTCMC_SANITIZE AND NOT FTCMC_FUZZ)
  if(Python3_Development.Module_FOUND AND pybind11_FOUND)
    set(FTCMC_PYTHON_DIR ${PROJECT_BINARY_DIR}/python PARENT_SCOPE)
    pybind11_add_module(ftcmc_python MODULE NO_EXTRAS python/module.cpp)
    target_link_libraries(ftcmc_python PRIVATE ftcmc::app)
    set_target_properties(ftcmc_python PROPERTIES OUTPUT_NAME _ftcmc LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python/ftcmc)
    # The package's Python files beside the module, refreshed at every build: PYTHONPATH=build/python.
    add_custom_target(ftcmc_python_files ALL
      COMMAND ${CMAKE_COMMAND} -E copy_directory ${CMAKE_CURRENT_SOURCE_DIR}/python/ftcmc ${PROJECT_BINARY_DIR}/python/ftcmc
      COMMENT "Copying the Python package ftcmc")
    add_dependencies(ftcmc_python ftcmc_python_files)
    install(TARGETS ftcmc_python LIBRARY DESTINATION ${FTCMC_PYTHON_INSTALL_DIR}/ftcmc)
  else()
    # Refused rather than left out in silence: its tests would vanish with it.
    message(FATAL_ERROR "The Python module ftcmc needs pybind11-dev and python3-dev (bash cmake/install-deps.sh installs "
                        "them), or configure with -DFTCMC_PYTHON=OFF to build without it")
  endif()
endif()
