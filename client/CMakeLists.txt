# demctl: the command-line client. Talks to demd only through the API (dem_proto); shares the
# model (dem_model) with demd and the worker. Everything but main() is the library dem_cli,
# which tests/client links.
file(GLOB DEM_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc
     ${CMAKE_CURRENT_SOURCE_DIR}/report/*.cc)
list(REMOVE_ITEM DEM_CLI_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/main.cc)
add_library(dem_cli STATIC ${DEM_CLI_SOURCES})
target_link_libraries(dem_cli PUBLIC dem_proto dem_model)
# GCC 12 at -O3 warns falsely (-Wrestrict) about some std::string concatenations.
target_compile_options(dem_cli PRIVATE -Wno-restrict)
add_executable(demctl ${CMAKE_CURRENT_SOURCE_DIR}/main.cc)
target_link_libraries(demctl PRIVATE dem_cli)
target_compile_options(demctl PRIVATE -Wno-restrict)
