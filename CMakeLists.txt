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
pkg_check_modules(FLANN REQUIRED IMPORTED_TARGET flann)
find_package(PNG REQUIRED)
find_library(ANN_LIBRARY NAMES ann REQUIRED)
find_path(ANN_INCLUDE_DIR ANN/ANN.h REQUIRED)
add_library(ann_lib UNKNOWN IMPORTED)
set_target_properties(ann_lib PROPERTIES IMPORTED_LOCATION "${ANN_LIBRARY}"
  INTERFACE_INCLUDE_DIRECTORIES "${ANN_INCLUDE_DIR}")

add_subdirectory(src)
add_subdirectory(apps/rescuemap)
add_subdirectory(server)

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
