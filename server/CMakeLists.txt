# Live mapping server (HTTP + SSE) around the mapper. Built when its sources exist.
# Boost.Beast / Boost.Asio (header-only, Debian libboost-dev) serve HTTP; see
# docs/server.md for why not cpp-httplib. cpp-httplib (libcpp-httplib-dev) is
# only the tests' client (GLOBAL: tests/ links it).
find_package(Boost 1.70 CONFIG)
pkg_check_modules(HTTPLIB IMPORTED_TARGET GLOBAL cpp-httplib)
find_package(Threads REQUIRED)
file(GLOB_RECURSE server_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(server_srcs AND Boost_FOUND)
  add_library(rescuemap_server STATIC ${server_srcs})
  add_library(rescuemap::server ALIAS rescuemap_server)
  target_include_directories(rescuemap_server PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(rescuemap_server PUBLIC rescuemap::pipeline rescuemap::io rescuemap::rescuemap
    PRIVATE Boost::headers nlohmann_json::nlohmann_json fmt::fmt yaml-cpp Threads::Threads)
  # Beast's string_view is std::string_view (it is boost::string_view otherwise).
  target_compile_definitions(rescuemap_server PRIVATE BOOST_BEAST_USE_STD_STRING_VIEW)
  # `--profile NAME` also looks in the source tree's profiles/.
  target_compile_definitions(rescuemap_server PRIVATE RESCUEMAP_PROFILE_DIR="${PROJECT_SOURCE_DIR}/profiles")
  rescuemap_setup_target(rescuemap_server)
  # apps/rescuemap is configured before this folder, so the link to the program
  # (and the switch that turns `rescuemap serve` on) is made from here. The
  # viewer's bundle, when built (web/dist), is the default web root.
  if(TARGET rescuemap)
    target_link_libraries(rescuemap PRIVATE rescuemap::server)
    target_compile_definitions(rescuemap PRIVATE RESCUEMAP_HAVE_SERVER=1
      RESCUEMAP_DEFAULT_WEB_ROOT_DIR="${PROJECT_SOURCE_DIR}/web/dist")
  endif()
elseif(server_srcs)
  message(WARNING "Boost.Beast not found (apt-get install libboost-dev): rescuemap serve is not built")
endif()
