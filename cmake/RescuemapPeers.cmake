# The optional peer libraries of the search layer (ANN, FLANN). Sets
# RESCUEMAP_HAVE_ANN / RESCUEMAP_HAVE_FLANN and defines the imported targets
# rescuemap_peer::ann and PkgConfig::FLANN. cmake/rescuemapConfig.cmake.in runs
# the same lookups for a consumer of the installed package (the search layer is
# a static library, so its consumers link what it was built with).
set(RESCUEMAP_HAVE_ANN OFF)
if(RESCUEMAP_WITH_ANN)
  find_library(ANN_LIBRARY NAMES ann)
  find_path(ANN_INCLUDE_DIR ANN/ANN.h)
  if(ANN_LIBRARY AND ANN_INCLUDE_DIR)
    set(RESCUEMAP_HAVE_ANN ON)
    add_library(rescuemap_peer::ann UNKNOWN IMPORTED)
    set_target_properties(rescuemap_peer::ann PROPERTIES IMPORTED_LOCATION "${ANN_LIBRARY}"
      INTERFACE_INCLUDE_DIRECTORIES "${ANN_INCLUDE_DIR}")
  else()
    message(STATUS "ANN not found (apt-get install libann-dev): the ann and ann-bd backends are not built")
  endif()
endif()
set(RESCUEMAP_HAVE_FLANN OFF)
if(RESCUEMAP_WITH_FLANN)
  pkg_check_modules(FLANN IMPORTED_TARGET flann)
  if(FLANN_FOUND)
    set(RESCUEMAP_HAVE_FLANN ON)
  else()
    message(STATUS "FLANN not found (apt-get install libflann-dev): the flann and flann-rand backends are not built")
  endif()
endif()
