find_package(GTest REQUIRED)
include(GoogleTest)

add_executable(ftcmc_tests
  model/test_state.cpp model/test_plant.cpp model/test_icing.cpp model/test_actuators.cpp
  model/test_atmosphere.cpp model/test_plant_batch.cpp util/test_vmath.cpp run/test_lockstep.cpp run/test_session.cpp run/test_parallel_error.cpp
  sim/test_integrators.cpp sim/test_open_loop.cpp
  trim/test_trim.cpp solvers/test_nlopt_minimize.cpp
  io/test_ini.cpp io/test_paths.cpp model/test_aircraft_file.cpp io/test_hdf5.cpp
  cli/test_cli.cpp
  control/test_ndi.cpp control/test_rbf.cpp control/test_airspeed_hold.cpp control/test_indi.cpp control/test_paper_law.cpp control/test_controller.cpp control/test_reference.cpp observer/test_ndo.cpp observer/test_ndo_design.cpp
  faults/test_faults.cpp sensors/test_sensors.cpp sensors/test_normal_stream.cpp sim/test_closed_loop.cpp sim/test_paper_scenario.cpp
  sim/test_scenario_file.cpp sim/test_monitor.cpp store/test_journal.cpp store/test_output.cpp campaign/test_distributions.cpp campaign/test_design.cpp campaign/test_keys.cpp campaign/test_campaign_file.cpp
  stats/test_stats.cpp stats/test_sensitivity.cpp cli/test_campaign_cli.cpp cli/test_reliability.cpp
  search/test_subset_simulation.cpp search/test_cross_entropy.cpp search/test_design_point.cpp search/test_rare.cpp post/test_query.cpp io/test_sha256.cpp control/test_fmu_description.cpp)
target_link_libraries(ftcmc_tests PRIVATE ftcmc GTest::gtest_main)
target_include_directories(ftcmc_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(ftcmc_tests PRIVATE
  FTCMC_TEST_DATA_DIR="${PROJECT_BINARY_DIR}/${FTCMC_DATA_SUBDIR}"
  FTCMC_CLI="$<TARGET_FILE:ftcmc_cli>")
add_dependencies(ftcmc_tests ftcmc_cli ftcmc_data)

# CTest labels, one of them on every test (ctest -L LABEL):
#   unit         fast checks of one piece against its definition or a reference (ctest -L unit)
#   integration  the CLI and the file formats end to end, processes started, killed and resumed
#   statistical  estimators checked against analytic values over many samples (Sobol', HSIC, subset simulation, cross-entropy IS)
#   cluster      the real Slurm and mpirun (cli.cluster)
#   install      the installed package and an out-of-tree consumer (install.find_package)
# and `long` beside `integration` on the process tests that take minutes under a sanitizer; the
# sanitizer pass of .ci/run runs unit and integration without long, the Release pass runs everything.
set(statistical_tests
    "Distributions.MomentsMatch*:Distributions.TruncatedNormalTails*:Sobol.*WithinBootstrapIntervals:Sobol.*Converges"
    ":Sobol.BootstrapCoverage*:Hsic.LowRankMatchesExactAt10000:Hsic.IndependentColumns*:Hsic.DetectsUncorrelated*"
    ":Hsic.IshigamiGivenData:SubsetSimulation.Linear*:SubsetSimulation.Parabolic:SubsetSimulation.*Goal*"
    ":CrossEntropy.Linear*:CrossEntropy.Parabolic:CrossEntropy.SeriesSystem*:CrossEntropy.Noisy*:CrossEntropy.Pf1e5*:CrossEntropy.ImportanceSampling*")
string(JOIN "" statistical_tests ${statistical_tests})
set(long_tests Reliability.RandomDamageToAKilledJournalLosesNoIntactRun Reliability.ASecondWriterIsRefusedAtOnceAndTheFileHoldsEveryRow
    Reliability.SignalsDuringTheAssemblyStillWriteThePartialFile Reliability.ResumeChecksTheCampaignAndResumesAPartialFileWithoutItsJournal)
set(integration_tests "Cli.*:CampaignCli.*:Reliability.*:Airframes.*")
set(test_env "FTCMC_DATA_DIR=${PROJECT_BINARY_DIR}/${FTCMC_DATA_SUBDIR}")
gtest_discover_tests(ftcmc_tests DISCOVERY_TIMEOUT 60 TEST_FILTER "-${statistical_tests}:${integration_tests}"
  PROPERTIES ENVIRONMENT "${test_env}" LABELS unit)
gtest_discover_tests(ftcmc_tests DISCOVERY_TIMEOUT 60 TEST_FILTER "${statistical_tests}"
  PROPERTIES ENVIRONMENT "${test_env}" LABELS statistical)
gtest_discover_tests(ftcmc_tests DISCOVERY_TIMEOUT 60 TEST_FILTER "${integration_tests}"
  PROPERTIES ENVIRONMENT "${test_env}" LABELS integration)
# A discovered test's properties cannot hold a list: the second label comes from a file CTest reads
# after the discovered tests (a name that no longer exists is an error there, not a silent miss).
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/long_labels.cmake "set_tests_properties(${long_tests} PROPERTIES LABELS \"integration;long\")\n")
set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${CMAKE_CURRENT_BINARY_DIR}/long_labels.cmake)

# Allocation counting replaces the global operator new: its own executable.
add_executable(ftcmc_alloc_tests sim/test_allocations.cpp)
target_link_libraries(ftcmc_alloc_tests PRIVATE ftcmc GTest::gtest_main)
target_compile_definitions(ftcmc_alloc_tests PRIVATE FTCMC_TEST_DATA_DIR="${PROJECT_BINARY_DIR}/${FTCMC_DATA_SUBDIR}"
                          FTCMC_TEST_FMU="${CMAKE_CURRENT_BINARY_DIR}/fmu/pd.fmu")
add_dependencies(ftcmc_alloc_tests ftcmc_data ftcmc_test_fmus)
gtest_discover_tests(ftcmc_alloc_tests DISCOVERY_TIMEOUT 60 PROPERTIES ENVIRONMENT "${test_env}" LABELS unit)

# Analysis scripts' tests, with Debian's interpreter (the python3 first on PATH may lack h5py).
find_program(DEBIAN_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH REQUIRED)
add_test(NAME install.find_package
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install/check_install.sh ${PROJECT_BINARY_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/install/consumer
          ${PROJECT_SOURCE_DIR}/examples/custom_controller)
set_tests_properties(install.find_package PROPERTIES TIMEOUT 600 LABELS install)

add_test(NAME cli.hostile_files COMMAND ${DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_hostile_files.py -v)
set_tests_properties(cli.hostile_files PROPERTIES LABELS "integration"
  ENVIRONMENT "FTCMC_CLI=$<TARGET_FILE:ftcmc_cli>;FTCMC_DATA_DIR=${PROJECT_BINARY_DIR}/${FTCMC_DATA_SUBDIR}" TIMEOUT 300)

add_test(NAME cli.sensitivity COMMAND ${DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_sensitivity.py -v)
set_tests_properties(cli.sensitivity PROPERTIES LABELS "integration;long"
  ENVIRONMENT "FTCMC_CLI=$<TARGET_FILE:ftcmc_cli>;FTCMC_DATA_DIR=${PROJECT_BINARY_DIR}/${FTCMC_DATA_SUBDIR}" TIMEOUT 600)

add_test(NAME cli.simd COMMAND ${DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_simd.py -v)
set_tests_properties(cli.simd PROPERTIES LABELS "integration"
  ENVIRONMENT "FTCMC_CLI=$<TARGET_FILE:ftcmc_cli>;FTCMC_DATA_DIR=${PROJECT_BINARY_DIR}/${FTCMC_DATA_SUBDIR}" TIMEOUT 600)

add_test(NAME cli.outputs COMMAND ${DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_outputs.py -v)
set_tests_properties(cli.outputs PROPERTIES LABELS "integration"
  ENVIRONMENT "FTCMC_CLI=$<TARGET_FILE:ftcmc_cli>;FTCMC_DATA_DIR=${PROJECT_BINARY_DIR}/${FTCMC_DATA_SUBDIR}" TIMEOUT 600)

add_test(NAME cli.shards COMMAND ${DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_shards.py -v)
set_tests_properties(cli.shards PROPERTIES LABELS "integration;long"
  ENVIRONMENT "FTCMC_CLI=$<TARGET_FILE:ftcmc_cli>;FTCMC_DATA_DIR=${PROJECT_BINARY_DIR}/${FTCMC_DATA_SUBDIR}" TIMEOUT 900)

# The real engines (Slurm, mpirun): skipped, and shown as such, where their packages are missing;
# .ci/run installs them and sets FTCMC_REQUIRE_CLUSTER=1 so that they cannot be skipped there.
add_test(NAME cli.cluster COMMAND ${DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_cluster.py)
set_tests_properties(cli.cluster PROPERTIES LABELS "cluster" SKIP_RETURN_CODE 77 TIMEOUT 900
  ENVIRONMENT "FTCMC_CLI=$<TARGET_FILE:ftcmc_cli>;FTCMC_DATA_DIR=${PROJECT_BINARY_DIR}/${FTCMC_DATA_SUBDIR}")

add_test(NAME analysis.python
  COMMAND ${DEBIAN_PYTHON3} -m unittest discover -s ${PROJECT_SOURCE_DIR}/analysis/tests -t ${PROJECT_SOURCE_DIR}/analysis -v)
set_tests_properties(analysis.python PROPERTIES LABELS "integration"
  ENVIRONMENT "FTCMC_CLI=$<TARGET_FILE:ftcmc_cli>;FTCMC_DATA_DIR=${PROJECT_BINARY_DIR}/${FTCMC_DATA_SUBDIR};PYTHONDONTWRITEBYTECODE=1"
  TIMEOUT 600)

add_test(NAME search.cli COMMAND ${DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/search/test_search_cli.py -v)
set_tests_properties(search.cli PROPERTIES LABELS "integration;long"
  ENVIRONMENT "FTCMC_CLI=$<TARGET_FILE:ftcmc_cli>;FTCMC_DATA_DIR=${PROJECT_BINARY_DIR}/${FTCMC_DATA_SUBDIR}" TIMEOUT 900)

# Every shipped law and every kind of file against the digests recorded before the campaign was
# compiled once (the model/run split): results stay bit-identical through that redesign.
add_test(NAME sim.model_identity COMMAND ${DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/sim/model_identity.py check)
set_tests_properties(sim.model_identity PROPERTIES LABELS "integration;long"
  ENVIRONMENT "FTCMC_CLI=$<TARGET_FILE:ftcmc_cli>;FTCMC_DATA_DIR=${PROJECT_BINARY_DIR}/${FTCMC_DATA_SUBDIR}" TIMEOUT 900)

# The shipped laws against the digests recorded before they moved behind control::Controller.
add_test(NAME sim.paper_identity COMMAND ${DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/sim/paper_identity.py check)
set_tests_properties(sim.paper_identity PROPERTIES LABELS "integration"
  ENVIRONMENT "FTCMC_CLI=$<TARGET_FILE:ftcmc_cli>;FTCMC_DATA_DIR=${PROJECT_BINARY_DIR}/${FTCMC_DATA_SUBDIR}" TIMEOUT 600)

# The key documentation against `ftcmc keys` (fast: a few invocations of the binary).
add_test(NAME cli.keys COMMAND ${DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_keys.py -v)
set_tests_properties(cli.keys PROPERTIES LABELS "unit"
  ENVIRONMENT "FTCMC_CLI=$<TARGET_FILE:ftcmc_cli>;FTCMC_DATA_DIR=${PROJECT_BINARY_DIR}/${FTCMC_DATA_SUBDIR}" TIMEOUT 120)

# Files of an earlier build (tests/store/data/6164a06) still summarise, replay and merge as they did.
add_test(NAME store.old_files COMMAND ${DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/store/test_old_files.py -v)
set_tests_properties(store.old_files PROPERTIES LABELS "integration"
  ENVIRONMENT "FTCMC_CLI=$<TARGET_FILE:ftcmc_cli>;FTCMC_DATA_DIR=${PROJECT_BINARY_DIR}/${FTCMC_DATA_SUBDIR}" TIMEOUT 300)

add_test(NAME post.query COMMAND ${DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/post/test_query.py -v)
set_tests_properties(post.query PROPERTIES LABELS "integration"
  ENVIRONMENT "FTCMC_CLI=$<TARGET_FILE:ftcmc_cli>;FTCMC_DATA_DIR=${PROJECT_BINARY_DIR}/${FTCMC_DATA_SUBDIR}" TIMEOUT 300)

add_test(NAME campaign.fault_modes COMMAND ${DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/campaign/test_fault_modes.py -v)
set_tests_properties(campaign.fault_modes PROPERTIES LABELS "integration"
  ENVIRONMENT "FTCMC_CLI=$<TARGET_FILE:ftcmc_cli>;FTCMC_DATA_DIR=${PROJECT_BINARY_DIR}/${FTCMC_DATA_SUBDIR}" TIMEOUT 300)

# FMI: a law in C built as an FMU's binary and zipped with its description (the FMU the tests fly,
# and the variants test_fmu.py makes of it), and the CLI with the C++ PD law of
# examples/custom_controller beside it, for the bit-for-bit comparison of the two.
add_library(ftcmc_test_law MODULE control/fmu/test_law.c)
set_target_properties(ftcmc_test_law PROPERTIES PREFIX "" C_VISIBILITY_PRESET hidden)
target_include_directories(ftcmc_test_law PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(ftcmc_test_law PRIVATE m)
# Built as a user's FMU would be, without the sanitizers of a sanitizer build: UBSan would stop at
# the null write that is its crash test before the fault ftcmc must survive.
target_compile_options(ftcmc_test_law PRIVATE -fno-sanitize=all)
target_link_options(ftcmc_test_law PRIVATE -fno-sanitize=all)
set(fmu_dir ${CMAKE_CURRENT_BINARY_DIR}/fmu)
add_custom_command(OUTPUT ${fmu_dir}/pd.fmu
  COMMAND ${CMAKE_COMMAND} -E rm -rf ${fmu_dir}/pd ${fmu_dir}/pd.fmu
  COMMAND ${CMAKE_COMMAND} -E make_directory ${fmu_dir}/pd/binaries/linux64
  COMMAND ${CMAKE_COMMAND} -E copy $<TARGET_FILE:ftcmc_test_law> ${fmu_dir}/pd/binaries/linux64/
  COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/control/fmu/pd.xml ${fmu_dir}/pd/modelDescription.xml
  COMMAND ${CMAKE_COMMAND} -E chdir ${fmu_dir}/pd ${CMAKE_COMMAND} -E tar cf ../pd.fmu --format=zip modelDescription.xml binaries
  DEPENDS ftcmc_test_law ${CMAKE_CURRENT_SOURCE_DIR}/control/fmu/pd.xml
  COMMENT "Packing the test FMU pd.fmu")
add_custom_target(ftcmc_test_fmus ALL DEPENDS ${fmu_dir}/pd.fmu)
add_executable(ftcmc_pd_cli ${PROJECT_SOURCE_DIR}/examples/custom_controller/main.cpp ${PROJECT_SOURCE_DIR}/examples/custom_controller/pd_law.cpp)
target_link_libraries(ftcmc_pd_cli PRIVATE ftcmc)
add_test(NAME control.fmu COMMAND ${DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/control/test_fmu.py -v)
set_tests_properties(control.fmu PROPERTIES LABELS "integration"
  ENVIRONMENT "FTCMC_CLI=$<TARGET_FILE:ftcmc_cli>;FTCMC_PD_CLI=$<TARGET_FILE:ftcmc_pd_cli>;FTCMC_TEST_FMU=${fmu_dir}/pd.fmu;FTCMC_DATA_DIR=${PROJECT_BINARY_DIR}/${FTCMC_DATA_SUBDIR}"
  TIMEOUT 900)

# The Python module (import ftcmc): pytest with Debian's interpreter, the package from the build tree.
if(TARGET ftcmc_python)
  set(ftcmc_python_env
    "PYTHONPATH=${FTCMC_PYTHON_DIR}:${PROJECT_SOURCE_DIR}/examples/python"
    "FTCMC_CLI=$<TARGET_FILE:ftcmc_cli>" "FTCMC_PD_CLI=$<TARGET_FILE:ftcmc_pd_cli>"
    "FTCMC_DATA_DIR=${PROJECT_BINARY_DIR}/${FTCMC_DATA_SUBDIR}" "PYTHONDONTWRITEBYTECODE=1")
  add_test(NAME python.module COMMAND ${DEBIAN_PYTHON3} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python/test_module.py)
  set_tests_properties(python.module PROPERTIES LABELS "integration" ENVIRONMENT "${ftcmc_python_env}" TIMEOUT 600)
endif()
if(TARGET ftcmc_python)
  add_test(NAME python.openturns COMMAND ${DEBIAN_PYTHON3} -m pytest -q -s -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python/test_openturns.py)
  set_tests_properties(python.openturns PROPERTIES LABELS "statistical" ENVIRONMENT "${ftcmc_python_env}" TIMEOUT 900)
endif()
# The report's web page in headless Chromium (the reader ftcmc.files from the source tree).
add_test(NAME analysis.report_html COMMAND ${DEBIAN_PYTHON3} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python/test_report.py)
set_tests_properties(analysis.report_html PROPERTIES LABELS "integration" TIMEOUT 600
  ENVIRONMENT "FTCMC_CLI=$<TARGET_FILE:ftcmc_cli>;FTCMC_DATA_DIR=${PROJECT_BINARY_DIR}/${FTCMC_DATA_SUBDIR};PYTHONDONTWRITEBYTECODE=1")
if(TARGET ftcmc_python)
  add_test(NAME python.notebook COMMAND ${DEBIAN_PYTHON3} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python/test_notebook.py)
  set_tests_properties(python.notebook PROPERTIES LABELS "integration" ENVIRONMENT "${ftcmc_python_env}" TIMEOUT 600)
endif()
