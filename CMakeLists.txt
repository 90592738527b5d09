cmake_minimum_required(VERSION 3.25)
project(slurry VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SLURRY_WERROR "Treat compiler warnings as errors" OFF)
option(SLURRY_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(SLURRY_NATIVE "Optimise for this machine's CPU (-march=native)" OFF)
option(SLURRY_TESTS "Build the test suite" ON)
# Distributed runs (core/comm.*, docs/mpi.md): ON builds with MPI when find_package finds it and
# falls back to the serial build (one rank) when it does not; OFF never looks for it.
option(SLURRY_MPI "Build with MPI when it is found (OpenMPI: Debian's libopenmpi-dev)" ON)

# Nothing reads errno after maths calls; without it sqrt/log inline fully.
add_compile_options(-fno-math-errno)

find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(Threads REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(tomlplusplus 3 REQUIRED)
find_package(CLI11 REQUIRED)
# Checkpoints (io/hdf5_file.*): the C API of Debian's libhdf5-dev (serial). FindHDF5 test-compiles
# a C program, hence the C language.
enable_language(C)
find_package(HDF5 REQUIRED COMPONENTS C)
set(SLURRY_HAVE_MPI OFF)
if(SLURRY_MPI)
  find_package(MPI COMPONENTS C CXX)
  if(MPI_FOUND)
    set(SLURRY_HAVE_MPI ON)
    message(STATUS "slurry: MPI found (MPI ${MPI_C_VERSION}): distributed runs enabled")
  else()
    message(STATUS "slurry: MPI not found: serial build (one rank)")
  endif()
endif()

add_library(slurry_warnings INTERFACE)
target_compile_options(slurry_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion
  # GCC 12 reports false positives in std::string at -O3 (GCC bug 105329).
  $<$<CXX_COMPILER_ID:GNU>:-Wno-restrict>)
if(SLURRY_WERROR)
  target_compile_options(slurry_warnings INTERFACE -Werror)
endif()
if(SLURRY_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(SLURRY_NATIVE)
  add_compile_options(-march=native)
endif()

# The engine: every module under src/slurry except the CLI front-end's main().
file(GLOB_RECURSE SLURRY_SOURCES CONFIGURE_DEPENDS src/slurry/*.cpp)
list(FILTER SLURRY_SOURCES EXCLUDE REGEX ".*/app/main\\.cpp$")
add_library(slurry_lib STATIC ${SLURRY_SOURCES})
# The pair kernel, the fluid sampling and the viscous stress divergence at every register width
# and their scalar forms must round alike: no fused multiply-add may be formed (AVX-512F and -march=native have them; docs/performance.md, issue 7
# seventh pass).
set_source_files_properties(src/slurry/interactions/pair_forces.cpp src/slurry/coupling/coupling_lanes.cpp src/slurry/fluid/viscous_stress.cpp
                            PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
target_include_directories(slurry_lib PUBLIC src)
target_link_libraries(slurry_lib PUBLIC OpenMP::OpenMP_CXX fmt::fmt nlohmann_json::nlohmann_json
                      tomlplusplus::tomlplusplus CLI11::CLI11 PRIVATE slurry_warnings)
target_link_libraries(slurry_lib PUBLIC HDF5::HDF5)
if(SLURRY_HAVE_MPI)
  # Only core/comm.cpp includes mpi.h (the C API); the rest of the engine sees slurry::Comm.
  target_link_libraries(slurry_lib PUBLIC MPI::MPI_C)
  target_compile_definitions(slurry_lib PUBLIC SLURRY_HAVE_MPI=1)
endif()
target_compile_definitions(slurry_lib PUBLIC SLURRY_VERSION="${PROJECT_VERSION}")

add_executable(slurry src/slurry/app/main.cpp)
target_link_libraries(slurry PRIVATE slurry_lib slurry_warnings)

# The pressure solve alone (docs/performance.md, "Issue 7, session 10: the fluid step"): built with
# everything so that it keeps compiling; run build/default/pressure_solve.
add_executable(pressure_solve bench/pressure_solve.cpp)
target_link_libraries(pressure_solve PRIVATE slurry_lib slurry_warnings)
# Are the CPUs equally fast right now? Run before quoting 2-thread speed-ups (docs/performance.md,
# "The two vCPUs"): build/default/vcpu_probe.
add_executable(vcpu_probe bench/vcpu_probe.cpp)
target_link_libraries(vcpu_probe PRIVATE slurry_warnings Threads::Threads)
set_target_properties(slurry PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

if(SLURRY_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
