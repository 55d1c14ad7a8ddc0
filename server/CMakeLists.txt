# Live mapping server (HTTP + SSE) around the mapper. Built when its sources exist.
file(GLOB_RECURSE server_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(server_srcs)
  add_library(rescuemap_server STATIC ${server_srcs})
  add_library(rescuemap::server ALIAS rescuemap_server)
  target_include_directories(rescuemap_server PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(rescuemap_server PUBLIC rescuemap::io rescuemap::rescuemap)
  rescuemap_setup_target(rescuemap_server)
endif()
