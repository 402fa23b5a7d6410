# The DEM engine: a library with no gRPC, protobuf or SQLite dependency.
file(GLOB DEM_ENGINE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/engine/*.cc)
add_library(dem_engine STATIC ${DEM_ENGINE_SOURCES})
target_link_libraries(dem_engine PUBLIC dem_model Eigen3::Eigen OpenMP::OpenMP_CXX)
# The engine never reads errno after sqrt; without this GCC guards every square root in the
# contact kernel with a NaN check and a library call (measured 2-3 % of a collapse step).
# -Wno-psabi: the lane packs are passed by value between inline functions only; GCC's note
# that an AVX-sized vector changes the ABI on a non-AVX build does not apply.
target_compile_options(dem_engine PRIVATE -fno-math-errno -Wno-psabi)
# The contact loop and the clump motion are compiled for SSE2, AVX2 and AVX-512 and picked at
# run time, the neighbour list's candidate scan for AVX-512 beside the scalar one; no FMA
# contraction there, so that every width (and every worker's CPU) gives the same bits.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/engine/pair_forces.cc
                            ${CMAKE_CURRENT_SOURCE_DIR}/engine/clump_motion.cc
                            ${CMAKE_CURRENT_SOURCE_DIR}/engine/neighbor_list.cc
                            PROPERTIES COMPILE_OPTIONS -ffp-contract=off)

# The scene format: JSON, the scene parser and a scene's rules as the service takes it
# (scene_input.h). Engine headers for the types, no engine code: demd links this one to
# validate scenes at submission.
set(DEM_SCENE_FORMAT_SOURCES
    ${CMAKE_CURRENT_SOURCE_DIR}/scene/json.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/scene/json_patch.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/scene/json_reader.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/scene/json_writer.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/scene/scene.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/scene/scene_input.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/scene/scene_objects.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/scene/size_distribution.cc)
add_library(dem_scene_format STATIC ${DEM_SCENE_FORMAT_SOURCES})
target_link_libraries(dem_scene_format PUBLIC dem_model Eigen3::Eigen)

# Terrain: DEMs read with GDAL, release polygons with OGR, GeoTIFF and GeoJSON outputs.
file(GLOB DEM_TERRAIN_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/terrain/*.cc)
add_library(dem_terrain STATIC ${DEM_TERRAIN_SOURCES})
target_link_libraries(dem_terrain PUBLIC dem_engine GDAL::GDAL)

# Scene building and the offline runner (JSON scenes); engine-only (and GDAL for terrain).
file(GLOB DEM_SCENE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/scene/*.cc)
list(REMOVE_ITEM DEM_SCENE_SOURCES ${DEM_SCENE_FORMAT_SOURCES})
add_library(dem_scene STATIC ${DEM_SCENE_SOURCES})
target_link_libraries(dem_scene PUBLIC dem_scene_format dem_engine dem_terrain)

# Sweep statistics and least-squares fits: plain numbers in, plain numbers out (Eigen only).
# demd links this one to answer GetSweepStats without linking the engine.
add_library(dem_stats STATIC ${CMAKE_CURRENT_SOURCE_DIR}/analysis/fit.cc
                             ${CMAKE_CURRENT_SOURCE_DIR}/analysis/sweep_stats.cc)
target_link_libraries(dem_stats PUBLIC Eigen3::Eigen)

# Deposit metrics: pure functions over snapshots (engine types only).
file(GLOB DEM_ANALYSIS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/analysis/*.cc)
list(REMOVE_ITEM DEM_ANALYSIS_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/analysis/fit.cc
                                      ${CMAKE_CURRENT_SOURCE_DIR}/analysis/sweep_stats.cc)
add_library(dem_analysis STATIC ${DEM_ANALYSIS_SOURCES})
target_link_libraries(dem_analysis PUBLIC dem_engine dem_stats)

# The paper's flume: presets, cases, the case runner and its result files.
file(GLOB DEM_SCENARIO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/scenario/*.cc)
add_library(dem_scenario STATIC ${DEM_SCENARIO_SOURCES})
target_link_libraries(dem_scenario PUBLIC dem_scene dem_analysis dem_model)
# The version header, regenerated on every build (see version.cmake).
set(DEMSVC_VERSION_HEADER ${CMAKE_CURRENT_BINARY_DIR}/generated/demsvc_version.h)
add_custom_target(demsvc_version
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUT=${DEMSVC_VERSION_HEADER}
          -DBASE=${PROJECT_VERSION} -DOVERRIDE=${DEMSVC_VERSION_OVERRIDE} -DGIT=${GIT_EXECUTABLE}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/version.cmake
  BYPRODUCTS ${DEMSVC_VERSION_HEADER}
  COMMENT "Version header"
  VERBATIM)
add_dependencies(dem_scenario demsvc_version)
target_include_directories(dem_scenario PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)

# The worker's side of the service: lease, run, stream progress, upload (gRPC).
file(GLOB DEM_SERVE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/serve/*.cc)
add_library(dem_serve STATIC ${DEM_SERVE_SOURCES})
find_package(OpenSSL REQUIRED)
target_link_libraries(dem_serve PUBLIC dem_scenario dem_proto dem_model_proto spdlog::spdlog
                      OpenSSL::Crypto)

add_executable(dem-worker ${CMAKE_CURRENT_SOURCE_DIR}/main.cc)
target_link_libraries(dem-worker PRIVATE dem_serve dem_scenario spdlog::spdlog)
