# libFuzzer targets (clang only): the INI, aircraft, scenario and campaign parsers, the journal
# reader, the HDF5 readers behind summary, replay and resume, merge's reader, --shard's parser of
# the launchers' environment, and an FMU's archive and modelDescription.xml. Built by -DFTCMC_FUZZ=ON, run by
# tests/fuzz/run_fuzzers.sh for a bounded time each with ASan and UBSan.
set(fuzz_targets fuzz_ini fuzz_aircraft fuzz_scenario fuzz_campaign fuzz_journal fuzz_campaign_file fuzz_merge fuzz_shard_env fuzz_fmu)
foreach(t ${fuzz_targets})
  add_executable(${t} ${t}.cpp)
  target_link_libraries(${t} PRIVATE ftcmc)
  target_include_directories(${t} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_options(${t} PRIVATE -fsanitize=fuzzer)
  target_link_options(${t} PRIVATE -fsanitize=fuzzer)
  target_compile_definitions(${t} PRIVATE FTCMC_FUZZ_DATA_DIR="${PROJECT_BINARY_DIR}/${FTCMC_DATA_SUBDIR}")
  add_dependencies(${t} ftcmc_data)
endforeach()
target_link_libraries(fuzz_campaign_file PRIVATE hdf5::hdf5)
target_link_libraries(fuzz_merge PRIVATE hdf5::hdf5)
add_custom_target(fuzzers DEPENDS ${fuzz_targets})
