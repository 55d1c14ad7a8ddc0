# The core: pure computation on Eigen types, no file or network I/O.
# One static library per layer, bottom up; rescuemap::rescuemap bundles them
# (the "core library": everything but I/O). core = geometry types.
rescuemap_layer(core     DEPS Eigen3::Eigen)
rescuemap_layer(search   DEPS rescuemap::core TBB::tbb PRIVATE_DEPS nanoflann::nanoflann ann_lib PkgConfig::FLANN)
rescuemap_layer(icp      DEPS rescuemap::search)
rescuemap_layer(mapping  DEPS rescuemap::icp)
rescuemap_layer(sensor   DEPS rescuemap::core)
rescuemap_layer(sim      DEPS rescuemap::sensor TBB::tbb)
rescuemap_layer(eval     DEPS rescuemap::search PRIVATE_DEPS nanoflann::nanoflann)
# terrain: elevation and traversability grids, OctoMap export (Debian liboctomap-dev).
find_package(octomap REQUIRED)
rescuemap_layer(terrain  DEPS rescuemap::core PRIVATE_DEPS octomap octomath)

add_library(rescuemap_all_core_layers INTERFACE)
add_library(rescuemap::rescuemap ALIAS rescuemap_all_core_layers)
target_link_libraries(rescuemap_all_core_layers INTERFACE rescuemap::core rescuemap::search rescuemap::icp
  rescuemap::mapping rescuemap::sensor rescuemap::sim rescuemap::eval rescuemap::terrain)

# The I/O edge: file formats, trajectories, dumps, images. Depends on the core,
# never the other way round.
# ROS bags (src/io/bag): the chunk codecs, rosbag2's sqlite3 storage and its metadata.yaml.
find_package(BZip2 REQUIRED)
find_package(ZLIB REQUIRED)
pkg_check_modules(BAG_CODECS REQUIRED IMPORTED_TARGET liblz4 libzstd sqlite3)
rescuemap_layer(io DEPS rescuemap::rescuemap PRIVATE_DEPS PkgConfig::LZF PNG::PNG nlohmann_json::nlohmann_json
  BZip2::BZip2 ZLIB::ZLIB PkgConfig::BAG_CODECS yaml-cpp)
rescuemap_unity(rescuemap_io_impl)
