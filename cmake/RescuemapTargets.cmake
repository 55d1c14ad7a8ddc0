# Per-target settings for our own code. Third-party code never sees these.
include(GNUInstallDirs)

# rescuemap_setup_target(<target>): warnings (as errors), optimisation flags,
# sanitizers. Called on every library, executable, test and benchmark we own.
function(rescuemap_setup_target tgt)
  target_compile_options(${tgt} PRIVATE -Wall -Wextra -Wpedantic -Wshadow
    -Wnon-virtual-dtor -Wold-style-cast -Wcast-align
    # GCC 12 reports false positives inside its own AVX-512 intrinsics headers
    # when Eigen code is inlined (__m512d __Y = __Y in avx512fintrin.h).
    $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>
    # GCC 12 -Wrestrict false positives in libstdc++'s std::string inlined at -O3
    # (GCC bug 105329).
    $<$<CXX_COMPILER_ID:GNU>:-Wno-restrict>)
  if(RESCUEMAP_UNITY)
    # A unity build makes every .cpp an included file, and GCC then reports a
    # class using a type from that file's anonymous namespace as if it were
    # declared in a header.
    target_compile_options(${tgt} PRIVATE $<$<CXX_COMPILER_ID:GNU>:-Wno-subobject-linkage>)
  endif()
  if(RESCUEMAP_WERROR)
    target_compile_options(${tgt} PRIVATE -Werror)
  endif()
  if(RESCUEMAP_NATIVE AND NOT RESCUEMAP_SANITIZE)
    target_compile_options(${tgt} PRIVATE -march=native)
  endif()
  if(RESCUEMAP_SANITIZE)
    target_compile_options(${tgt} PRIVATE -fsanitize=address,undefined -fno-omit-frame-pointer
      -fno-sanitize-recover=undefined)
    target_link_options(${tgt} PRIVATE -fsanitize=address,undefined)
  endif()
endfunction()

# rescuemap_layer(<name> DEPS <targets...> [PRIVATE_DEPS <targets...>] [EXCLUDE <files...>]):
# one static library per layer of the core, built from src/<name>/**.cpp (less
# EXCLUDE, paths relative to src/<name>) with headers in include/rescuemap/<name>/.
# Layers may only depend on layers below them; the linker enforces it. The target
# is rescuemap_<name>_impl, used as rescuemap::<name> both here (an alias) and in
# the installed package (its export name; cmake/RescuemapInstall.cmake).
function(rescuemap_layer name)
  cmake_parse_arguments(L "" "" "DEPS;PRIVATE_DEPS;EXCLUDE" ${ARGN})
  file(GLOB_RECURSE srcs CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/${name}/*.cpp)
  foreach(x ${L_EXCLUDE})
    list(REMOVE_ITEM srcs ${PROJECT_SOURCE_DIR}/src/${name}/${x})
  endforeach()
  set(tgt rescuemap_${name}_impl)
  if(NOT srcs)
    # A layer still being written: headers only for now.
    add_library(${tgt} INTERFACE)
    target_include_directories(${tgt} INTERFACE $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
      $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
    target_link_libraries(${tgt} INTERFACE ${L_DEPS})
  else()
    add_library(${tgt} STATIC ${srcs})
    set_target_properties(${tgt} PROPERTIES OUTPUT_NAME rescuemap_${name} POSITION_INDEPENDENT_CODE ON)
    target_include_directories(${tgt} PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
      $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
    target_link_libraries(${tgt} PUBLIC ${L_DEPS} PRIVATE ${L_PRIVATE_DEPS})
    rescuemap_setup_target(${tgt})
  endif()
  set_target_properties(${tgt} PROPERTIES EXPORT_NAME ${name})
  add_library(rescuemap::${name} ALIAS ${tgt})
endfunction()

# rescuemap_unity(<target>): with RESCUEMAP_UNITY, compile the target as a unity
# build (CMake batches of 8 sources per translation unit), so Eigen, gtest, CLI11
# and json are parsed once per batch instead of once per file. Measured here: 18 s
# instead of 65 s CPU for five CLI test files. Only for targets whose speed is not
# measured: merging sources changes GCC's per-unit inlining decisions, and a
# unity build of the search layer made nanoflann 20 % slower against our kdtree
# in bench-nns (ratio 1.68x instead of 1.40x in interleaved runs on the idle
# machine), which would skew the peer comparison.
function(rescuemap_unity tgt)
  if(RESCUEMAP_UNITY)
    set_target_properties(${tgt} PROPERTIES UNITY_BUILD ON)
  endif()
endfunction()
