# The installable package: `cmake --install` puts the library layers, their
# headers and a CMake package (rescuemapConfig.cmake, its version file and the
# exported targets) under the prefix, so that a consumer writes
#   find_package(rescuemap REQUIRED)
#   target_link_libraries(app PRIVATE rescuemap::rescuemap rescuemap::io)
# (tests/consumer/ is such a project; scripts/test_consumer.sh builds it against
# a fresh install). Installed: the core layers (rescuemap::core, config, search, icp,
# mapping, sensor, sim, eval, terrain, bundled as rescuemap::rescuemap), rescuemap::io and
# rescuemap::pipeline (scan sources and the mapping session).
# Not installed: the program, the server and the map profiles (front ends).
include(CMakePackageConfigHelpers)
set(RESCUEMAP_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/rescuemap)

install(TARGETS rescuemap_core_impl rescuemap_config_impl rescuemap_search_impl rescuemap_icp_impl rescuemap_mapping_impl
                rescuemap_sensor_impl rescuemap_sim_impl rescuemap_eval_impl rescuemap_terrain_impl
                rescuemap_all_core_layers
                rescuemap_io_impl rescuemap_pipeline_impl
        EXPORT rescuemapTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/rescuemap DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT rescuemapTargets NAMESPACE rescuemap:: DESTINATION ${RESCUEMAP_INSTALL_CMAKEDIR})

configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/rescuemapConfig.cmake.in
  ${PROJECT_BINARY_DIR}/rescuemapConfig.cmake INSTALL_DESTINATION ${RESCUEMAP_INSTALL_CMAKEDIR})
# 0.x: a minor version may break the API, so only the same minor version is compatible.
write_basic_package_version_file(${PROJECT_BINARY_DIR}/rescuemapConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/rescuemapConfig.cmake ${PROJECT_BINARY_DIR}/rescuemapConfigVersion.cmake
        DESTINATION ${RESCUEMAP_INSTALL_CMAKEDIR})
