# The service's shared model: what demd, dem-worker and demctl all mean by an error (Status),
# a case and its rules (CaseSpec, the flume's parameter table), what no worker runs (limits),
# the scalars of a result, and how outside text goes into messages and XML. No engine, no gRPC,
# no SQLite: the engine links it, and so do the layers above it.
add_library(dem_model STATIC ${CMAKE_CURRENT_SOURCE_DIR}/status.cc ${CMAKE_CURRENT_SOURCE_DIR}/xml.cc
            ${CMAKE_CURRENT_SOURCE_DIR}/result_scalars.cc ${CMAKE_CURRENT_SOURCE_DIR}/text.cc
            ${CMAKE_CURRENT_SOURCE_DIR}/flume_params.cc ${CMAKE_CURRENT_SOURCE_DIR}/case_spec.cc
            ${CMAKE_CURRENT_SOURCE_DIR}/states.cc ${CMAKE_CURRENT_SOURCE_DIR}/queue_policy.cc
            ${CMAKE_CURRENT_SOURCE_DIR}/flags.cc)

# The API's case message as the model's CaseSpec (demd and the worker); needs the generated
# messages, so it is apart from dem_model, which the engine links.
add_library(dem_model_proto STATIC ${CMAKE_CURRENT_SOURCE_DIR}/case_proto.cc)
target_link_libraries(dem_model_proto PUBLIC dem_model dem_proto)
