# The DEM engine: a library with no gRPC, protobuf or SQLite dependency.
file(GLOB DEM_ENGINE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/engine/*.cc)
add_library(dem_engine STATIC ${DEM_ENGINE_SOURCES})
target_link_libraries(dem_engine PUBLIC Eigen3::Eigen OpenMP::OpenMP_CXX)
# The engine never reads errno after sqrt; without this GCC guards every square root in the
# contact kernel with a NaN check and a library call (measured 2-3 % of a collapse step).
# -Wno-psabi: the lane packs are passed by value between inline functions only; GCC's note
# that an AVX-sized vector changes the ABI on a non-AVX build does not apply.
target_compile_options(dem_engine PRIVATE -fno-math-errno -Wno-psabi)

# Scene loading and the offline runner (JSON scenes); also engine-only.
file(GLOB DEM_SCENE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/scene/*.cc)
add_library(dem_scene STATIC ${DEM_SCENE_SOURCES})
target_link_libraries(dem_scene PUBLIC dem_engine)

# Deposit metrics and sweep statistics: pure functions over snapshots (engine types only).
file(GLOB DEM_ANALYSIS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/analysis/*.cc)
add_library(dem_analysis STATIC ${DEM_ANALYSIS_SOURCES})
target_link_libraries(dem_analysis PUBLIC dem_engine)

# The paper's flume: presets, cases, the case runner and its result files.
file(GLOB DEM_SCENARIO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/scenario/*.cc)
add_library(dem_scenario STATIC ${DEM_SCENARIO_SOURCES})
target_link_libraries(dem_scenario PUBLIC dem_scene dem_analysis)
target_compile_definitions(dem_scenario PRIVATE DEMSVC_VERSION="${DEMSVC_VERSION_STRING}")

add_executable(dem-worker ${CMAKE_CURRENT_SOURCE_DIR}/main.cc)
target_link_libraries(dem-worker PRIVATE dem_scenario spdlog::spdlog)
