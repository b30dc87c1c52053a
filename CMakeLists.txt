cmake_minimum_required(VERSION 3.25)
project(ftcmc VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(FTCMC_BUILD_TESTS "Build the test suite" ON)
option(FTCMC_BUILD_BENCH "Build the benchmarks" ON)
option(FTCMC_NATIVE "Compile with -march=native (binaries are not portable)" OFF)
option(FTCMC_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(FTCMC_FUZZ "Build the libFuzzer targets (clang; ASan + UBSan + coverage)" OFF)

include(GNUInstallDirs)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(SUNDIALS REQUIRED)
find_package(NLopt REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(Boost REQUIRED COMPONENTS program_options)
find_package(OpenMP REQUIRED COMPONENTS CXX)

# Build-tree layout mirrors the install layout (bin/, share/ftcmc/) so that the CLI finds its data
# relative to its own location in both.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
set(FTCMC_DATA_SUBDIR ${CMAKE_INSTALL_DATADIR}/ftcmc)


add_compile_options("$<$<COMPILE_LANGUAGE:CXX>:-Wall;-Wextra;-Wpedantic>")
# No fused multiply-add contraction anywhere: the scalar path and every SIMD width must round the
# same operations the same way (a run's bits may not depend on its lane, the width or the ISA).
add_compile_options(-ffp-contract=off)
if(FTCMC_NATIVE)
  add_compile_options(-march=native)
endif()
if(FTCMC_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(FTCMC_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "FTCMC_FUZZ needs clang: CC=clang CXX=clang++ cmake -DFTCMC_FUZZ=ON ...")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

add_subdirectory(src)

# Shipped data: copied into the build tree's share/ftcmc on every build, installed beside the CLI.
add_custom_target(ftcmc_data ALL
  COMMAND ${CMAKE_COMMAND} -E copy_directory ${PROJECT_SOURCE_DIR}/campaigns
          ${PROJECT_BINARY_DIR}/${FTCMC_DATA_SUBDIR}
  COMMENT "Copying shipped aircraft and campaign data")
install(DIRECTORY campaigns/ DESTINATION ${FTCMC_DATA_SUBDIR})
install(PROGRAMS analysis/plot_timeseries.py analysis/plot_run.py analysis/campaign_report.py DESTINATION ${FTCMC_DATA_SUBDIR}/analysis)
install(FILES analysis/ftcmc_h5.py analysis/report_html.py DESTINATION ${FTCMC_DATA_SUBDIR}/analysis)

if(FTCMC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(FTCMC_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(FTCMC_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

# Package config so another project can find_package(ftcmc) and link ftcmc::ftcmc.
include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/ftcmcConfig.cmake.in ${PROJECT_BINARY_DIR}/ftcmcConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ftcmc)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/ftcmcConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/ftcmcConfig.cmake ${PROJECT_BINARY_DIR}/ftcmcConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ftcmc)
install(EXPORT ftcmcTargets NAMESPACE ftcmc:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ftcmc)

# The README's first Quick-start command: the paper scenario with its figures, then a few hundred
# runs of the paper_robustness campaign on 2 threads with its summary, sensitivity and report, and a
# worst-case search of the hard box.
find_program(FTCMC_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
set(qs ${PROJECT_BINARY_DIR}/quickstart)
set(FTCMC_QUICKSTART_RUNS 300 CACHE STRING "Runs of paper_robustness in the quickstart target")
add_custom_target(quickstart
  COMMAND ${CMAKE_COMMAND} -E make_directory ${qs}
  COMMAND $<TARGET_FILE:ftcmc_cli> simulate paper --out ${qs}/paper.h5 --force
  COMMAND ${FTCMC_PYTHON3} ${PROJECT_SOURCE_DIR}/analysis/plot_run.py ${qs}/paper.h5 --out ${qs}/paper
  COMMAND $<TARGET_FILE:ftcmc_cli> campaign paper_robustness --runs ${FTCMC_QUICKSTART_RUNS} --threads 2
          --out ${qs}/paper_robustness.h5 --force
  COMMAND $<TARGET_FILE:ftcmc_cli> sensitivity ${qs}/paper_robustness.h5
  COMMAND $<TARGET_FILE:ftcmc_cli> sensitivity ${qs}/paper_robustness.h5 --metric failure
  COMMAND ${FTCMC_PYTHON3} ${PROJECT_SOURCE_DIR}/analysis/campaign_report.py ${qs}/paper_robustness.h5 --out ${qs}/report
  COMMAND $<TARGET_FILE:ftcmc_cli> falsify falsify_hard --variant ndi_rbf_ndo --budget 300 --out ${qs}/worst_case.h5 --force
  DEPENDS ftcmc_cli ftcmc_data
  USES_TERMINAL
  COMMENT "Quick start: the paper scenario (${qs}/paper.h5, ${qs}/paper/*.png) and paper_robustness (${qs}/paper_robustness.h5, ${qs}/report/)")
# The Python module too, so that the README's Python lines work after the quick start.
if(TARGET ftcmc_python)
  add_dependencies(quickstart ftcmc_python)
endif()
