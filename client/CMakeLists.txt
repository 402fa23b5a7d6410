# demctl: the command-line client. Talks to demd only through the API (dem_proto).
file(GLOB DEMCTL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_executable(demctl ${DEMCTL_SOURCES})
target_link_libraries(demctl PRIVATE dem_proto)
