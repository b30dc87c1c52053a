# A downstream project: finds the installed ftcmc and links ftcmc::ftcmc.
cmake_minimum_required(VERSION 3.25)
project(ftcmc_consumer LANGUAGES C CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(ftcmc REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE ftcmc::ftcmc)
