# Benchmarks: plain executables (bench_*.cpp, one each) and Google Benchmark
# micro-benchmarks. Peer libraries (PCL, Open3D) are optional and get their own
# targets without -march=native (see ../shared/docs/PITFALLS.md).
find_package(benchmark QUIET)
file(GLOB bench_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(src ${bench_srcs})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE rescuemap::pipeline rescuemap::io rescuemap::rescuemap fmt::fmt TBB::tbb)
  if(benchmark_FOUND)
    target_link_libraries(${name} PRIVATE benchmark::benchmark)
  endif()
  rescuemap_setup_target(${name})
endforeach()

# The mapping benchmarks map with the YAML profiles the CLI uses (profiles/).
foreach(tgt bench_map_throughput bench_map_hannover bench_sim_laps bench_terrain bench_lidar_run)
  target_link_libraries(${tgt} PRIVATE rescuemap_map_config)
  target_compile_definitions(${tgt} PRIVATE RESCUEMAP_PROFILES_DIR="${PROJECT_SOURCE_DIR}/profiles")
endforeach()

# bench_bag_read writes its MCAP input with zstd chunks itself.
pkg_check_modules(BENCH_ZSTD REQUIRED IMPORTED_TARGET libzstd)
target_link_libraries(bench_bag_read PRIVATE PkgConfig::BENCH_ZSTD)

# --- ICP (bench_icp.cpp above; peers below) ---
foreach(tgt bench_icp bench_icp_basin bench_icp_kernels bench_map_throughput bench_map_hannover)
  if(TARGET ${tgt})
    target_compile_definitions(${tgt} PRIVATE RESCUEMAP_BENCH_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")
  endif()
endforeach()
# bench_icp_pairs: rescuemap's side of the GICP / point-to-point comparison with
# Open3D on bench_lidar_registration's pairs (bench/peers/run_gicp_vs_open3d.sh);
# an ordinary rescuemap benchmark (native flags), built with or without the peers.
add_executable(bench_icp_pairs ${CMAKE_CURRENT_SOURCE_DIR}/peers/bench_icp_pairs.cpp)
target_link_libraries(bench_icp_pairs PRIVATE rescuemap::rescuemap)
rescuemap_setup_target(bench_icp_pairs)

# bench_icp_peers: PCL IterativeClosestPoint and Open3D RegistrationICP on the
# same pair, built only where libpcl-dev / libopen3d-dev are installed. Its TU
# links no rescuemap library and is compiled without -march=native, with
# 16-byte Eigen alignment (Debian's peers are generic x86-64 builds).
# PCL 1.13's config (through VTK) references MPI::MPI_C, which FindMPI only
# defines with the C language enabled; without it, PCL is skipped.
include(CheckLanguage)
check_language(C)
if(CMAKE_C_COMPILER)
  enable_language(C)
  find_package(MPI QUIET COMPONENTS C)
endif()
if(TARGET MPI::MPI_C)
  find_package(PCL 1.10 QUIET COMPONENTS common kdtree search registration)
endif()
find_package(Open3D QUIET)
find_package(OpenMP QUIET COMPONENTS CXX)
if(PCL_FOUND OR Open3D_FOUND)
  add_executable(bench_icp_peers ${CMAKE_CURRENT_SOURCE_DIR}/peers/bench_icp_peers.cpp)
  target_compile_definitions(bench_icp_peers PRIVATE EIGEN_MAX_ALIGN_BYTES=16 EIGEN_MAX_STATIC_ALIGN_BYTES=16
    RESCUEMAP_BENCH_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")
  target_compile_options(bench_icp_peers PRIVATE -O2 -w)  # third-party headers: no -Werror, no -march=native
  if(PCL_FOUND)
    target_include_directories(bench_icp_peers SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
    target_link_libraries(bench_icp_peers PRIVATE ${PCL_LIBRARIES})
    target_compile_definitions(bench_icp_peers PRIVATE RESCUEMAP_HAVE_PCL)
  endif()
  # Debian's VTK asks for a bare -lhdf5, which lives in an MPI-flavoured folder.
  foreach(dir /usr/lib/x86_64-linux-gnu/hdf5/openmpi /usr/lib/x86_64-linux-gnu/hdf5/serial)
    if(EXISTS ${dir}/libhdf5.so)
      target_link_directories(bench_icp_peers PRIVATE ${dir})
      break()
    endif()
  endforeach()
  if(Open3D_FOUND)
    target_link_libraries(bench_icp_peers PRIVATE Open3D::Open3D)
    target_compile_definitions(bench_icp_peers PRIVATE RESCUEMAP_HAVE_OPEN3D)
  endif()
  if(OpenMP_CXX_FOUND)
    target_link_libraries(bench_icp_peers PRIVATE OpenMP::OpenMP_CXX)
  endif()
  if(NOT TARGET Eigen3::Eigen)
    find_package(Eigen3 REQUIRED NO_MODULE)
  endif()
  target_link_libraries(bench_icp_peers PRIVATE Eigen3::Eigen)
endif()

# The terrain benchmark on the simulated arena (issue 17) in CI: seed 1 mapped by metascan,
# its grid against the mesh's truth, with bounds a little below today's figures (docs/terrain.md:
# surface RMSE 1.8 cm, free right 87.3 %, blocked right 95.2 %, blocked called free 1.3 %, free
# called blocked 2.1 %; true poses 1.6 cm, 87.8 %, 95.2 %; 12 ms per scan), so a change that loses
# accuracy fails here, not only in the documented table. Bounds, not the targets (95 / 98 % and
# 2 cm are missed: docs/terrain.md).
if(RESCUEMAP_BUILD_TESTS)
  add_test(NAME BenchTerrain.ArenaSeed1WithinBounds COMMAND bench_terrain 1)
  set_tests_properties(BenchTerrain.ArenaSeed1WithinBounds PROPERTIES TIMEOUT 600 ENVIRONMENT
    "BENCH_TERRAIN_BOUNDS=rmse_cm=2.2,free=85,blocked=94.7,blocked_free=1.7,free_blocked=3.5,true_rmse_cm=2.2,true_free=86,true_blocked=94.7,update_ms=50")
endif()
