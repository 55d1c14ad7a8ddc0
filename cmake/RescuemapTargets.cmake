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
  if(CMAKE_UNITY_BUILD)
    # A unity build (scripts/build.sh turns it on: it halves the CI build) makes
    # every .cpp an included file, and GCC then reports a class using a type
    # from that file's anonymous namespace as if it were declared in a header.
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
