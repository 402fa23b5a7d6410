# demctl: the command-line client. Talks to demd only through the API (dem_proto); shares the
# model (dem_model) with demd and the worker.
file(GLOB DEMCTL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc
     ${CMAKE_CURRENT_SOURCE_DIR}/report/*.cc)
add_executable(demctl ${DEMCTL_SOURCES})
target_link_libraries(demctl PRIVATE dem_proto dem_model)
# GCC 12 at -O3 warns falsely (-Wrestrict) about some std::string concatenations.
target_compile_options(demctl PRIVATE -Wno-restrict)
