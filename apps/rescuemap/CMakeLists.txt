# The command-line program: one file per subcommand, main.cpp dispatches.
file(GLOB app_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
# The YAML profiles of `rescuemap map` (profiles/map-*.yaml onto MapperParams) are a
# library of their own, so that the mapping benchmarks read the same profiles
# instead of restating them in C++.
list(REMOVE_ITEM app_srcs ${CMAKE_CURRENT_SOURCE_DIR}/map_config.cpp)
add_library(rescuemap_map_config STATIC ${CMAKE_CURRENT_SOURCE_DIR}/map_config.cpp)
target_include_directories(rescuemap_map_config PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rescuemap_map_config PUBLIC rescuemap::rescuemap yaml-cpp)
rescuemap_setup_target(rescuemap_map_config)
add_executable(rescuemap ${app_srcs})
target_link_libraries(rescuemap PRIVATE rescuemap_map_config rescuemap::pipeline rescuemap::io rescuemap::rescuemap CLI11::CLI11
  nlohmann_json::nlohmann_json fmt::fmt yaml-cpp TBB::tbb)
# `rescuemap serve`: server/ (configured after this folder) links itself into
# this program and sets RESCUEMAP_HAVE_SERVER when it is built.
rescuemap_setup_target(rescuemap)
rescuemap_unity(rescuemap)
