# facelight_prt: precomputed radiance transfer — per-vertex SH transfer vectors (diffuse unshadowed, shadowed by ray
# casting, one or more interreflection bounces), the versioned binary asset format (.flprt, versions 1 and 2) and the
# find placement (find.toml: a find's pose in the marker layout's frame, and its checks).
#
# Ray casting uses Embree 3 (Debian: libembree-dev). FACELIGHT_WITH_EMBREE=OFF, or Embree absent, builds the
# portable brute-force caster instead (O(triangles) per ray: fine for tests and small models, slow for big ones).
option(FACELIGHT_WITH_EMBREE "Ray-cast visibility for transfer baking with Embree 3" ON)
set(facelight_prt_caster src/ray_caster_none.cpp)
if(FACELIGHT_WITH_EMBREE)
  find_package(embree 3 QUIET)
  if(embree_FOUND)
    message(STATUS "facelight_prt: Embree ${embree_VERSION} found: transfer baking uses Embree ray casting")
    set(facelight_prt_caster src/ray_caster_embree.cpp)
  else()
    message(WARNING "facelight_prt: FACELIGHT_WITH_EMBREE is ON but Embree 3 was not found (install libembree-dev). "
                    "Falling back to the brute-force ray caster: correct, but O(triangles) per ray.")
  endif()
else()
  message(STATUS "facelight_prt: FACELIGHT_WITH_EMBREE=OFF: transfer baking uses the brute-force ray caster")
endif()

add_library(facelight_prt STATIC
  src/ray_caster.cpp
  ${facelight_prt_caster}
  src/transfer.cpp
  src/prt_asset.cpp
  src/find_placement.cpp
)
target_include_directories(facelight_prt PUBLIC include)
target_link_libraries(facelight_prt PUBLIC facelight_core facelight_mesh facelight_sh)
# The find placement TOML (find_placement.hpp). Debian: libtomlplusplus-dev.
find_package(tomlplusplus 3 REQUIRED)
target_link_libraries(facelight_prt PRIVATE tomlplusplus::tomlplusplus)
if(facelight_prt_caster STREQUAL "src/ray_caster_embree.cpp")
  target_link_libraries(facelight_prt PRIVATE embree)
endif()
