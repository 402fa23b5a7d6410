# demd: the gRPC server. Links the API, SQLite, the flume's parameter table and the scene parser
# (dem_scene_format, for validation)
# and the sweep statistics; never the engine.
find_package(OpenSSL REQUIRED)
file(GLOB DEM_SERVER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
list(REMOVE_ITEM DEM_SERVER_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/main.cc)
add_library(dem_server STATIC ${DEM_SERVER_SOURCES})
target_link_libraries(dem_server PUBLIC dem_model dem_model_proto dem_proto dem_stats dem_scene_format SQLite::SQLite3
                                        spdlog::spdlog OpenSSL::Crypto)

add_executable(demd ${CMAKE_CURRENT_SOURCE_DIR}/main.cc)
target_link_libraries(demd PRIVATE dem_server gRPC::grpc++_reflection)
