cmake_minimum_required(VERSION 3.25)
project(rescuemap VERSION 0.1.0 LANGUAGES CXX)

# Target-based build: no directory-wide flags. Every option below is applied
# per target through the helper functions in cmake/RescuemapTargets.cmake.
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# -march=native stays the default (the benchmarks compare against peers on this
# machine), and it is safe for an installed library because rescuemap::core pins
# Eigen's alignment to 16 bytes for every consumer (EIGEN_MAX_ALIGN_BYTES, see
# src/CMakeLists.txt and docs/architecture.md). A library meant for other CPUs is
# configured with -DRESCUEMAP_NATIVE=OFF (it then runs on any x86-64).
option(RESCUEMAP_NATIVE "Compile our own targets with -march=native" ON)
option(RESCUEMAP_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(RESCUEMAP_WERROR "Treat warnings as errors on our own targets" ON)
option(RESCUEMAP_BUILD_TESTS "Build the GoogleTest suite" ON)
option(RESCUEMAP_BUILD_BENCH "Build the benchmarks" ON)
option(RESCUEMAP_BUILD_FUZZ "Build libFuzzer targets (needs clang)" OFF)
# Unity builds of the targets whose speed nobody measures (tests, the CLI, file
# formats): see rescuemap_unity() in cmake/RescuemapTargets.cmake.
option(RESCUEMAP_UNITY "Unity-build the tests, the CLI and the io layer (faster full builds)" OFF)

include(cmake/RescuemapTargets.cmake)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nanoflann REQUIRED)
find_package(TBB REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(fmt REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LZF REQUIRED IMPORTED_TARGET liblzf)
find_package(PNG REQUIRED)
# ANN and FLANN are benchmark peers of the search layer, not needed by it: when
# found (and not switched off) they add the "ann", "ann-bd", "flann" and
# "flann-rand" backends and their bench-nns columns; when absent the build is
# complete without them and the search factory reports those names as not built.
option(RESCUEMAP_WITH_ANN "Build the ANN peer backends if libann-dev is found" ON)
option(RESCUEMAP_WITH_FLANN "Build the FLANN peer backends if libflann-dev is found" ON)
include(cmake/RescuemapPeers.cmake)

add_subdirectory(src)
add_subdirectory(apps/rescuemap)
add_subdirectory(server)
include(cmake/RescuemapInstall.cmake)

if(RESCUEMAP_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(RESCUEMAP_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(RESCUEMAP_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()
