# The API: C++ messages and gRPC stubs generated from proto/dem/v1 (and the standard health
# protocol for clients). Generated into the build tree; include as "dem/v1/job.pb.h".
set(DEM_PROTOS dem/v1/case.proto dem/v1/job.proto dem/v1/job_service.proto
               dem/v1/worker_service.proto grpc/health/v1/health.proto)
set(DEM_PROTO_OUT ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${DEM_PROTO_OUT})
find_program(GRPC_CPP_PLUGIN grpc_cpp_plugin REQUIRED)

set(DEM_PROTO_SOURCES)
foreach(proto ${DEM_PROTOS})
  string(REGEX REPLACE "\\.proto$" "" stem ${proto})
  set(outs ${DEM_PROTO_OUT}/${stem}.pb.cc ${DEM_PROTO_OUT}/${stem}.pb.h
           ${DEM_PROTO_OUT}/${stem}.grpc.pb.cc ${DEM_PROTO_OUT}/${stem}.grpc.pb.h)
  add_custom_command(
    OUTPUT ${outs}
    COMMAND protobuf::protoc --proto_path=${CMAKE_CURRENT_SOURCE_DIR}
            --cpp_out=${DEM_PROTO_OUT} --grpc_out=${DEM_PROTO_OUT}
            --plugin=protoc-gen-grpc=${GRPC_CPP_PLUGIN} ${proto}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${proto} ${DEM_PROTOS}
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}
    COMMENT "protoc ${proto}")
  list(APPEND DEM_PROTO_SOURCES ${outs})
endforeach()

add_library(dem_proto STATIC ${DEM_PROTO_SOURCES} ${CMAKE_CURRENT_SOURCE_DIR}/client_credentials.cc)
target_include_directories(dem_proto PUBLIC ${DEM_PROTO_OUT})
target_link_libraries(dem_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)
target_include_directories(dem_proto PUBLIC ${PROJECT_SOURCE_DIR})
# Generated code only: its warnings are protoc's.
set_source_files_properties(${DEM_PROTO_SOURCES} PROPERTIES COMPILE_OPTIONS -w)
