# One GoogleTest executable per layer, built from tests/<layer>/*.cpp.
include(GoogleTest)

function(rescuemap_test layer)
  cmake_parse_arguments(T "" "" "DEPS" ${ARGN})
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${layer}/*.cpp)
  if(NOT srcs)
    return()
  endif()
  add_executable(test_${layer} ${srcs})
  target_include_directories(test_${layer} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(test_${layer} PRIVATE ${T_DEPS} GTest::gtest GTest::gtest_main)
  # Tests read the real scans as ../shared/data from the repository root.
  target_compile_definitions(test_${layer} PRIVATE
    RESCUEMAP_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data"
    RESCUEMAP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    RESCUEMAP_BINARY_DIR="${PROJECT_BINARY_DIR}")
  rescuemap_setup_target(test_${layer})
  rescuemap_unity(test_${layer})
  gtest_discover_tests(test_${layer} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${layer})
endfunction()

rescuemap_test(core    DEPS rescuemap::core)
rescuemap_test(search  DEPS rescuemap::search rescuemap::io)
rescuemap_test(icp     DEPS rescuemap::icp rescuemap::io)
rescuemap_test(mapping DEPS rescuemap::mapping rescuemap::eval rescuemap::io rescuemap::pipeline rescuemap::sim)
rescuemap_test(sensor  DEPS rescuemap::sensor rescuemap::io)
rescuemap_test(sim     DEPS rescuemap::sim rescuemap::io)
rescuemap_test(eval    DEPS rescuemap::eval rescuemap::io)
rescuemap_test(terrain DEPS rescuemap::terrain rescuemap::sim)
rescuemap_test(io      DEPS rescuemap::io PkgConfig::LZF)
rescuemap_test(pipeline DEPS rescuemap::pipeline rescuemap::io)
# ROS bags: the readers against independent writers (tests/bag/fixtures) and the suite's own sqlite3 writer.
find_package(SQLite3 REQUIRED)
rescuemap_test(bag     DEPS rescuemap::io SQLite::SQLite3)
if(TARGET rescuemap::server AND TARGET PkgConfig::HTTPLIB)
  rescuemap_test(server DEPS rescuemap::server PkgConfig::HTTPLIB)
endif()
# Tests of the command-line program run the built binary.
# The schemas and the profiles (tests/config): in-process, through the profile library of the CLI.
if(TARGET rescuemap_map_config)
  rescuemap_test(config DEPS rescuemap_map_config)
endif()
rescuemap_test(apps    DEPS rescuemap::io)
if(TARGET test_apps)
  add_dependencies(test_apps rescuemap)
  target_compile_definitions(test_apps PRIVATE RESCUEMAP_EXE="$<TARGET_FILE:rescuemap>")
endif()
# No path of a development machine in the tracked tree (issue 15).
add_test(NAME machine_paths COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/check_machine_paths.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(machine_paths PROPERTIES LABELS repo)
