# The command-line program: one file per subcommand, main.cpp dispatches.
file(GLOB app_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(rescuemap ${app_srcs})
target_link_libraries(rescuemap PRIVATE rescuemap::io rescuemap::rescuemap CLI11::CLI11
  nlohmann_json::nlohmann_json fmt::fmt yaml-cpp TBB::tbb)
if(TARGET rescuemap::server)
  target_link_libraries(rescuemap PRIVATE rescuemap::server)
endif()
rescuemap_setup_target(rescuemap)
