# Per-target settings for our own code. Third-party code never sees these.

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

# rescuemap_layer(<name> DEPS <targets...>): one static library per layer of the
# core, built from src/<name>/**.cpp with headers in include/rescuemap/<name>/.
# Layers may only depend on layers below them; the linker enforces it.
function(rescuemap_layer name)
  cmake_parse_arguments(L "" "" "DEPS;PRIVATE_DEPS" ${ARGN})
  file(GLOB_RECURSE srcs CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/${name}/*.cpp)
  if(NOT srcs)
    # A layer still being written: headers only for now.
    add_library(rescuemap_${name}_impl INTERFACE)
    target_include_directories(rescuemap_${name}_impl INTERFACE ${PROJECT_SOURCE_DIR}/include)
    target_link_libraries(rescuemap_${name}_impl INTERFACE ${L_DEPS})
    add_library(rescuemap::${name} ALIAS rescuemap_${name}_impl)
    return()
  endif()
  add_library(rescuemap_${name}_impl STATIC ${srcs})
  set_target_properties(rescuemap_${name}_impl PROPERTIES OUTPUT_NAME rescuemap_${name}
    POSITION_INDEPENDENT_CODE ON)
  target_include_directories(rescuemap_${name}_impl PUBLIC ${PROJECT_SOURCE_DIR}/include)
  target_link_libraries(rescuemap_${name}_impl PUBLIC ${L_DEPS} PRIVATE ${L_PRIVATE_DEPS})
  rescuemap_setup_target(rescuemap_${name}_impl)
  add_library(rescuemap::${name} ALIAS rescuemap_${name}_impl)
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
