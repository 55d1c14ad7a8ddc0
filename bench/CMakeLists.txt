# Benchmarks: plain executables (bench_*.cpp, one each) and Google Benchmark
# micro-benchmarks. Peer libraries (PCL, Open3D) are optional and get their own
# targets without -march=native (see ../shared/docs/PITFALLS.md).
find_package(benchmark QUIET)
file(GLOB bench_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(src ${bench_srcs})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE rescuemap::io rescuemap::rescuemap fmt::fmt TBB::tbb)
  if(benchmark_FOUND)
    target_link_libraries(${name} PRIVATE benchmark::benchmark)
  endif()
  rescuemap_setup_target(${name})
endforeach()
