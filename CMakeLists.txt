cmake_minimum_required(VERSION 3.25)
project(rescan_engine VERSION 0.1.0 LANGUAGES CXX C)

# Rescan engine: inductive instance segmentation of indoor rescans (Halber et al., ICCV 2019).
# Modules, one library each; a module uses only modules on the floors below it (no cycles):
#   0  core                                   (Eigen; the numbers GLSL shares, shaders/shared/*_grid.h)
#   1  points, io, spatial, gpu               each on core alone (spatial: Embree; gpu: Vulkan)
#   2  store <- io;  synth <- spatial (points, io inside);  vdb <- points (OpenVDB);
#      kernels <- gpu, points (+ shaders);  render <- gpu (+ shaders)
#   3  eval <- store, points;  propose <- kernels, vdb field, store;  arrange <- kernels, vdb;
#      transfer <- spatial, vdb surface, store
#   4  register <- arrange, kernels, vdb field
#   5  pipeline <- propose, arrange, register, transfer, eval (render and gpu inside only)
#   6  cli (the `rescan` tool) <- everything

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(RESCAN_WERROR "Treat warnings in our code as errors" OFF)
option(RESCAN_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(RESCAN_BUILD_TESTS "Build the GoogleTest suite" ON)
option(RESCAN_BUILD_BENCH "Build the Google Benchmark executables in bench/" ON)
option(RESCAN_BUILD_FUZZ "Build libFuzzer targets (needs clang)" OFF)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(RescanWarnings)
include(RescanModules)

find_package(Threads REQUIRED)
find_package(TBB CONFIG REQUIRED)                 # TBB::tbb (CONFIG: OpenVDB ships its own FindTBB)
find_package(Eigen3 3.4 CONFIG REQUIRED)          # Eigen3::Eigen
find_package(nlohmann_json 3 CONFIG REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(embree 3 CONFIG REQUIRED)            # target: embree
find_package(Vulkan REQUIRED COMPONENTS glslangValidator)  # Vulkan::Vulkan, Vulkan::glslangValidator
list(APPEND CMAKE_MODULE_PATH /usr/lib/x86_64-linux-gnu/cmake/OpenVDB)
find_package(OpenVDB REQUIRED COMPONENTS openvdb)  # OpenVDB::openvdb (needs libboost-iostreams-dev)
find_package(PkgConfig REQUIRED)
pkg_check_modules(STB REQUIRED IMPORTED_TARGET stb)          # libstb ships the implementations
pkg_check_modules(MAXFLOW REQUIRED IMPORTED_TARGET maxflow)  # Boykov-Kolmogorov max-flow (graph cuts)

if(RESCAN_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
  # Line tables only: the sanitizers' stack traces keep file:line, while full debug info of the
  # OpenVDB/Eigen templates made each statically linked test binary about 300 MB (8 GB a build).
  add_compile_options(-g1)
endif()

enable_testing()

add_subdirectory(shaders)
add_subdirectory(engine)
add_subdirectory(kernels)
add_subdirectory(vdb)
add_subdirectory(render)
add_subdirectory(engine/propose)
add_subdirectory(engine/arrange)
add_subdirectory(engine/register)
add_subdirectory(engine/transfer)
add_subdirectory(engine/pipeline)
add_subdirectory(engine/cli)
if(RESCAN_BUILD_TESTS)
  find_package(GTest CONFIG REQUIRED)
  add_subdirectory(tests)
endif()
if(RESCAN_BUILD_BENCH)
  find_package(benchmark CONFIG REQUIRED)
  add_subdirectory(bench)
endif()
if(RESCAN_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()
