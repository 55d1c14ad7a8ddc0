# libFuzzer targets, one per parser. Configure with clang:
#   cmake -S . -B build/fuzz -G Ninja -DCMAKE_CXX_COMPILER=clang++ -DRESCUEMAP_BUILD_FUZZ=ON \
#         -DRESCUEMAP_BUILD_TESTS=OFF -DRESCUEMAP_BUILD_BENCH=OFF
# scripts/fuzz.sh does this, builds the targets and runs each for a bounded time.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "RESCUEMAP_BUILD_FUZZ needs clang++ (libFuzzer): set CMAKE_CXX_COMPILER=clang++")
endif()

# The parsers and the core geometry they use, instrumented for coverage and sanitised
# (the regular rescuemap::io library is not: it is built without -fsanitize=fuzzer-no-link).
set(fuzz_parser_srcs
  ${PROJECT_SOURCE_DIR}/src/io/text_util.cpp
  ${PROJECT_SOURCE_DIR}/src/io/atomic_file.cpp
  ${PROJECT_SOURCE_DIR}/src/io/cloud_io.cpp
  ${PROJECT_SOURCE_DIR}/src/io/xyz_text_format.cpp
  ${PROJECT_SOURCE_DIR}/src/io/ply_format.cpp
  ${PROJECT_SOURCE_DIR}/src/io/pcd_format.cpp
  ${PROJECT_SOURCE_DIR}/src/io/kitti_bin_format.cpp
  ${PROJECT_SOURCE_DIR}/src/io/pose_io.cpp
  ${PROJECT_SOURCE_DIR}/src/io/trajectory_io.cpp)
file(GLOB fuzz_core_srcs CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/core/*.cpp)
set(fuzz_flags -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g -O1)

add_library(rescuemap_fuzz_parsers STATIC ${fuzz_parser_srcs} ${fuzz_core_srcs})
target_include_directories(rescuemap_fuzz_parsers PUBLIC ${PROJECT_SOURCE_DIR}/include PRIVATE ${PROJECT_SOURCE_DIR}/src/io)
target_link_libraries(rescuemap_fuzz_parsers PUBLIC Eigen3::Eigen PkgConfig::LZF)
target_compile_options(rescuemap_fuzz_parsers PRIVATE ${fuzz_flags} -fsanitize=fuzzer-no-link)

function(rescuemap_fuzzer name src)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE rescuemap_fuzz_parsers)
  target_compile_options(${name} PRIVATE ${fuzz_flags} -fsanitize=fuzzer ${ARGN})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
endfunction()

rescuemap_fuzzer(fuzz_uos       fuzz_cloud.cpp -DRESCUEMAP_FUZZ_FORMAT=kUos)
rescuemap_fuzzer(fuzz_xyz       fuzz_cloud.cpp -DRESCUEMAP_FUZZ_FORMAT=kXyz)
rescuemap_fuzzer(fuzz_ply       fuzz_cloud.cpp -DRESCUEMAP_FUZZ_FORMAT=kPly)
rescuemap_fuzzer(fuzz_pcd       fuzz_cloud.cpp -DRESCUEMAP_FUZZ_FORMAT=kPcd)
rescuemap_fuzzer(fuzz_kitti_bin fuzz_cloud.cpp -DRESCUEMAP_FUZZ_FORMAT=kKittiBin)
rescuemap_fuzzer(fuzz_pose      fuzz_pose.cpp)
rescuemap_fuzzer(fuzz_frames    fuzz_frames.cpp)
rescuemap_fuzzer(fuzz_trajectory fuzz_trajectory.cpp)

# The server's request-target decoder (issue 15); Beast's own parser is Boost's to fuzz.
add_executable(fuzz_http_target fuzz_http_target.cpp ${PROJECT_SOURCE_DIR}/server/src/http_target.cpp)
target_include_directories(fuzz_http_target PRIVATE ${PROJECT_SOURCE_DIR}/server/include)
target_compile_options(fuzz_http_target PRIVATE ${fuzz_flags} -fsanitize=fuzzer)
target_link_options(fuzz_http_target PRIVATE -fsanitize=fuzzer,address,undefined)
# ROS bags: the ROS 1 and MCAP container readers with the message decoders, and the decoders alone.
find_package(BZip2 REQUIRED)
find_package(ZLIB REQUIRED)
find_package(yaml-cpp REQUIRED)
pkg_check_modules(FUZZ_BAG_CODECS REQUIRED IMPORTED_TARGET liblz4 libzstd sqlite3)
file(GLOB fuzz_bag_srcs CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/io/bag/*.cpp)
list(REMOVE_ITEM fuzz_bag_srcs ${PROJECT_SOURCE_DIR}/src/io/bag/bag_scan_source.cpp ${PROJECT_SOURCE_DIR}/src/io/bag/tf_tree.cpp)
add_library(rescuemap_fuzz_bag STATIC ${fuzz_bag_srcs})
target_include_directories(rescuemap_fuzz_bag PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(rescuemap_fuzz_bag PUBLIC rescuemap_fuzz_parsers BZip2::BZip2 ZLIB::ZLIB PkgConfig::FUZZ_BAG_CODECS yaml-cpp)
target_compile_options(rescuemap_fuzz_bag PRIVATE ${fuzz_flags} -fsanitize=fuzzer-no-link)
rescuemap_fuzzer(fuzz_ros1_bag  fuzz_bag.cpp -DRESCUEMAP_FUZZ_FORMAT=1)
rescuemap_fuzzer(fuzz_mcap      fuzz_bag.cpp -DRESCUEMAP_FUZZ_FORMAT=2)
rescuemap_fuzzer(fuzz_ros_msg   fuzz_ros_msg.cpp)
foreach(t fuzz_ros1_bag fuzz_mcap fuzz_ros_msg)
  target_link_libraries(${t} PRIVATE rescuemap_fuzz_bag)
endforeach()
