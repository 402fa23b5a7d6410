# The service's shared model: what demd, dem-worker and demctl all mean by an error (Status)
# what no worker runs (limits), the scalars of a result and how text goes into XML. No engine, no gRPC, no SQLite: the engine links it, and so
# do the layers above it.
add_library(dem_model STATIC ${CMAKE_CURRENT_SOURCE_DIR}/status.cc ${CMAKE_CURRENT_SOURCE_DIR}/xml.cc
            ${CMAKE_CURRENT_SOURCE_DIR}/result_scalars.cc)
