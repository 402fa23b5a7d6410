# demctl: the command-line client. Talks to demd only through the API (dem_proto); shares the
# model (dem_model) with demd and the worker, and the scene parser (dem_scene_format: which
# files a scene names). Everything but main() is the library dem_cli,
# which tests/client links.
file(GLOB DEM_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc
     ${CMAKE_CURRENT_SOURCE_DIR}/report/*.cc)
list(REMOVE_ITEM DEM_CLI_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/main.cc)
add_library(dem_cli STATIC ${DEM_CLI_SOURCES})
target_link_libraries(dem_cli PUBLIC dem_proto dem_model dem_scene_format)
# GCC 12 at -O3 warns falsely (-Wrestrict) about some std::string concatenations.
target_compile_options(dem_cli PRIVATE -Wno-restrict)
add_executable(demctl ${CMAKE_CURRENT_SOURCE_DIR}/main.cc)
target_link_libraries(demctl PRIVATE dem_cli)
target_compile_options(demctl PRIVATE -Wno-restrict)

# The Python client (client/python/demsvc): the package copied into <build>/python beside the
# messages and stubs generated from proto/ (Debian's protoc and grpc_python_plugin, the
# python3-protobuf / python3-grpcio runtime). Use it with PYTHONPATH=<build>/python.
find_program(GRPC_PYTHON_PLUGIN grpc_python_plugin)
if(GRPC_PYTHON_PLUGIN)
  set(DEM_PY_OUT ${PROJECT_BINARY_DIR}/python)
  set(DEM_PY_PROTOS dem/v1/case.proto dem/v1/job.proto dem/v1/job_service.proto)
  set(DEM_PY_GEN ${DEM_PY_OUT}/dem/__init__.py ${DEM_PY_OUT}/dem/v1/__init__.py)
  set(DEM_PY_PROTO_FILES)
  foreach(proto ${DEM_PY_PROTOS})
    string(REGEX REPLACE "\\.proto$" "" stem ${proto})
    list(APPEND DEM_PY_GEN ${DEM_PY_OUT}/${stem}_pb2.py ${DEM_PY_OUT}/${stem}_pb2_grpc.py)
    list(APPEND DEM_PY_PROTO_FILES ${PROJECT_SOURCE_DIR}/proto/${proto})
  endforeach()
  file(GLOB DEM_PY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/python/demsvc/*.py)
  set(DEM_PY_COPIES)
  foreach(src ${DEM_PY_SOURCES})
    get_filename_component(name ${src} NAME)
    list(APPEND DEM_PY_COPIES ${DEM_PY_OUT}/demsvc/${name})
  endforeach()
  add_custom_command(
    OUTPUT ${DEM_PY_GEN} ${DEM_PY_COPIES}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${DEM_PY_OUT}/dem/v1 ${DEM_PY_OUT}/demsvc
    COMMAND protobuf::protoc --proto_path=${PROJECT_SOURCE_DIR}/proto
            --python_out=${DEM_PY_OUT} --grpc_python_out=${DEM_PY_OUT}
            --plugin=protoc-gen-grpc_python=${GRPC_PYTHON_PLUGIN} ${DEM_PY_PROTOS}
    COMMAND ${CMAKE_COMMAND} -E touch ${DEM_PY_OUT}/dem/__init__.py ${DEM_PY_OUT}/dem/v1/__init__.py
    COMMAND ${CMAKE_COMMAND} -E copy ${DEM_PY_SOURCES} ${DEM_PY_OUT}/demsvc/
    DEPENDS ${DEM_PY_PROTO_FILES} ${DEM_PY_SOURCES}
    COMMENT "Python client and stubs in ${DEM_PY_OUT}"
    VERBATIM)
  add_custom_target(python_client ALL DEPENDS ${DEM_PY_GEN} ${DEM_PY_COPIES})
else()
  message(STATUS "grpc_python_plugin not found: no Python client (apt install protobuf-compiler-grpc)")
endif()
