cmake_minimum_required(VERSION 3.20)
# C is enabled because CMake's FindHDF5 needs it.
project(segsweep VERSION 0.2.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")

option(SEGSWEEP_NATIVE "Tune for this machine's CPU (-march=native)" OFF)
option(SEGSWEEP_SANITIZE "Build with address and undefined-behaviour sanitizers" OFF)
option(SEGSWEEP_TESTS "Build the GoogleTest suites" ON)

# Bitwise determinism across thread counts and restarts relies on IEEE
# arithmetic exactly as written: no fast-math, no FMA contraction chosen by
# the compiler differently in different instantiations. sqrt need not set errno
# and FP exceptions are not trapped, so the contact law may run in SIMD lanes;
# neither changes a result.
add_compile_options(-Wall -Wextra -ffp-contract=off -fno-math-errno -fno-trapping-math)
if(SEGSWEEP_NATIVE)
  add_compile_options(-march=native)
endif()
if(SEGSWEEP_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.9 REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(CLI11 REQUIRED)

add_subdirectory(engine)
add_subdirectory(sweep)

if(SEGSWEEP_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
