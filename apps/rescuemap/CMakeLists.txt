# The command-line program: one file per subcommand, main.cpp dispatches.
file(GLOB app_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
# The YAML profiles of `rescuemap map` and `simulate` (profiles/map-*.yaml onto MapperParams,
# sim-*.yaml onto SimulationParams, through the schemas of rescuemap::config) are a
# library of their own, so that the mapping benchmarks and the tests read the same
# profiles instead of restating them in C++.
set(profile_srcs ${CMAKE_CURRENT_SOURCE_DIR}/map_config.cpp ${CMAKE_CURRENT_SOURCE_DIR}/sim_profile.cpp)
list(REMOVE_ITEM app_srcs ${profile_srcs})
add_library(rescuemap_map_config STATIC ${profile_srcs})
target_include_directories(rescuemap_map_config PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rescuemap_map_config PUBLIC rescuemap::rescuemap rescuemap::io yaml-cpp)
rescuemap_setup_target(rescuemap_map_config)
# The demo's mapper settings ship as profiles/demo.yaml; the program carries a copy
# (an installed binary has no source tree), regenerated whenever the file changes.
file(READ ${PROJECT_SOURCE_DIR}/profiles/demo.yaml RESCUEMAP_DEMO_PROFILE)
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/demo_profile.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/demo_profile.cpp @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/profiles/demo.yaml)
add_executable(rescuemap ${app_srcs} ${CMAKE_CURRENT_BINARY_DIR}/demo_profile.cpp)
target_link_libraries(rescuemap PRIVATE rescuemap_map_config rescuemap::pipeline rescuemap::io rescuemap::rescuemap CLI11::CLI11
  nlohmann_json::nlohmann_json fmt::fmt yaml-cpp TBB::tbb)
# `rescuemap serve`: server/ (configured after this folder) links itself into
# this program and sets RESCUEMAP_HAVE_SERVER when it is built.
rescuemap_setup_target(rescuemap)
rescuemap_unity(rescuemap)
