# An out-of-tree control law, built against an installed ftcmc:
#   cmake -S examples/custom_controller -B build-pd -DCMAKE_PREFIX_PATH=/path/to/ftcmc/prefix
#   cmake --build build-pd
#   FTCMC_DATA_DIR=/path/to/ftcmc/prefix/share/ftcmc build-pd/ftcmc_pd campaign smoke --set campaign.variants=pd,ndi_rbf_ndo --out pd.h5
cmake_minimum_required(VERSION 3.25)
project(ftcmc_pd LANGUAGES C CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(ftcmc REQUIRED)
add_executable(ftcmc_pd main.cpp pd_law.cpp)
target_link_libraries(ftcmc_pd PRIVATE ftcmc::ftcmc)
