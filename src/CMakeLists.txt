# The core: pure computation on Eigen types, no file or network I/O.
# One static library per layer, bottom up; rescuemap::rescuemap bundles them
# (the "core library": everything but I/O). core = geometry types.
rescuemap_layer(core     DEPS Eigen3::Eigen PRIVATE_DEPS TBB::tbb)
# ABI of the public types: with -march=native (AVX, AVX-512) Eigen would align
# fixed-size vectorisable members (Transform's 4x4 matrix, 6x6 blocks) to 32 or
# 64 bytes and take heap blocks from its own aligned allocator, so a consumer
# compiled without that flag would lay out the same structs differently and free
# those blocks with plain free(). Pinning Eigen's alignment to 16 bytes (the
# x86-64 baseline, as Debian's Eigen users such as PCL are built) in core's
# public interface gives every translation unit that uses rescuemap, ours and a
# consumer's, one layout whatever its -march. Vector code stays AVX: Eigen
# then uses unaligned loads, which cost nothing on aligned data on these CPUs.
target_compile_definitions(rescuemap_core_impl PUBLIC EIGEN_MAX_ALIGN_BYTES=16)

# config: the reflected parameter schemas (include/rescuemap/config/, header-only, on core);
# each layer spells its structs' schema next to them (icp_schema.hpp, mapper_schema.hpp, ...).
rescuemap_layer(config   DEPS rescuemap::core)
# The search layer's peer backends (ANN, FLANN) are compiled in only when found
# (cmake/RescuemapPeers.cmake); the factory reports the others as not built.
set(search_excluded)
set(search_peers)
if(RESCUEMAP_HAVE_ANN)
  list(APPEND search_peers rescuemap_peer::ann)
else()
  list(APPEND search_excluded backends/ann_index.cpp)
endif()
if(RESCUEMAP_HAVE_FLANN)
  list(APPEND search_peers PkgConfig::FLANN)
else()
  list(APPEND search_excluded backends/flann_index.cpp)
endif()
rescuemap_layer(search   DEPS rescuemap::core rescuemap::config TBB::tbb PRIVATE_DEPS nanoflann::nanoflann ${search_peers}
                EXCLUDE ${search_excluded})
target_compile_definitions(rescuemap_search_impl PRIVATE
  RESCUEMAP_HAVE_ANN=$<BOOL:${RESCUEMAP_HAVE_ANN}> RESCUEMAP_HAVE_FLANN=$<BOOL:${RESCUEMAP_HAVE_FLANN}>)
rescuemap_layer(icp      DEPS rescuemap::search rescuemap::config)
rescuemap_layer(mapping  DEPS rescuemap::icp)
rescuemap_layer(sensor   DEPS rescuemap::core rescuemap::config)
rescuemap_layer(sim      DEPS rescuemap::sensor rescuemap::config TBB::tbb)
rescuemap_layer(eval     DEPS rescuemap::search PRIVATE_DEPS nanoflann::nanoflann)
# terrain: elevation and traversability grids, OctoMap export (Debian liboctomap-dev);
# the dynamic-point filter finds neighbourhoods with the search layer (privately).
find_package(octomap REQUIRED)
rescuemap_layer(terrain  DEPS rescuemap::core rescuemap::config PRIVATE_DEPS rescuemap::search octomap octomath)

add_library(rescuemap_all_core_layers INTERFACE)
add_library(rescuemap::rescuemap ALIAS rescuemap_all_core_layers)
set_target_properties(rescuemap_all_core_layers PROPERTIES EXPORT_NAME rescuemap)
target_link_libraries(rescuemap_all_core_layers INTERFACE rescuemap::core rescuemap::config rescuemap::search rescuemap::icp
  rescuemap::mapping rescuemap::sensor rescuemap::sim rescuemap::eval rescuemap::terrain)

# The I/O edge: file formats, trajectories, dumps, images. Depends on the core
# layers it includes (core, sensor), never the other way round.
# ROS bags (src/io/bag): the chunk codecs, rosbag2's sqlite3 storage and its metadata.yaml.
find_package(BZip2 REQUIRED)
find_package(ZLIB REQUIRED)
pkg_check_modules(BAG_CODECS REQUIRED IMPORTED_TARGET liblz4 libzstd sqlite3)
rescuemap_layer(io DEPS rescuemap::core rescuemap::sensor PRIVATE_DEPS PkgConfig::LZF PNG::PNG nlohmann_json::nlohmann_json
  BZip2::BZip2 ZLIB::ZLIB PkgConfig::BAG_CODECS yaml-cpp)
rescuemap_unity(rescuemap_io_impl)

# The application seam (docs/architecture.md): scan sources for every input kind
# with one load-options struct and one pose rule, and the mapping session
# (source -> Mapper -> dump / map / observers) that map and serve both run.
rescuemap_layer(pipeline DEPS rescuemap::io rescuemap::mapping rescuemap::sim PRIVATE_DEPS fmt::fmt)
