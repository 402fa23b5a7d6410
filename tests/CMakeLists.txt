include(GoogleTest)

# Unit and validation tests of the engine, one binary; files mirror worker/engine/.
file(GLOB ENGINE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/engine/*_test.cc)
add_executable(engine_tests ${ENGINE_TEST_SOURCES})
target_link_libraries(engine_tests PRIVATE dem_engine GTest::gtest_main)
# The brute-force neighbour search without FMA contraction, as the engine's list is built (a
# DEMSVC_NATIVE build could otherwise fuse it and disagree on pairs within ulps of their cut).
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/engine/neighbor_list_test.cc
                            PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
# GCC 12 at -O3 warns falsely about std::string copies (as for server_tests below).
target_compile_options(engine_tests PRIVATE -Wno-restrict)
gtest_discover_tests(engine_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

file(GLOB SCENE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/scene/*_test.cc)
if(SCENE_TEST_SOURCES AND TARGET dem_scene)
  add_executable(scene_tests ${SCENE_TEST_SOURCES})
  target_link_libraries(scene_tests PRIVATE dem_scene GDAL::GDAL GTest::gtest_main)
  target_compile_definitions(scene_tests PRIVATE DEMSVC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(scene_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endif()

# Deposit analysis and the flume scenario.
file(GLOB ANALYSIS_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/analysis/*_test.cc
     ${CMAKE_CURRENT_SOURCE_DIR}/scenario/*_test.cc)
add_executable(flume_tests ${ANALYSIS_TEST_SOURCES})
target_link_libraries(flume_tests PRIVATE dem_scenario GTest::gtest_main)
target_compile_definitions(flume_tests PRIVATE DEMSVC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(flume_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)

add_subdirectory(bench)

# The shared model (model/): no engine, no server.
file(GLOB MODEL_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/model/*_test.cc)
add_executable(model_tests ${MODEL_TEST_SOURCES})
target_link_libraries(model_tests PRIVATE dem_model GTest::gtest_main)
target_compile_options(model_tests PRIVATE -Wno-restrict)
gtest_discover_tests(model_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 60)

# demd's store, validation and tokens (no engine).
file(GLOB SERVER_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/server/*_test.cc)
add_executable(server_tests ${SERVER_TEST_SOURCES} ${CMAKE_CURRENT_SOURCE_DIR}/server/fault_env.cc)
target_link_libraries(server_tests PRIVATE dem_server GTest::gtest_main)
# GCC 12 at -O3 warns falsely about std::string copies in gtest's message building.
target_compile_options(server_tests PRIVATE -Wno-restrict)
gtest_discover_tests(server_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)

# The worker's service layer (worker/serve): the API's result message from a case's result, and
# one set of case rules for the file, demd and the worker.
file(GLOB SERVE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/serve/*_test.cc)
add_executable(serve_tests ${SERVE_TEST_SOURCES})
target_link_libraries(serve_tests PRIVATE dem_serve dem_server GTest::gtest_main)
target_compile_options(serve_tests PRIVATE -Wno-restrict)
gtest_discover_tests(serve_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 60)

# demctl's formatting and flags (client/, without a server).
file(GLOB CLIENT_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/client/*_test.cc)
add_executable(client_tests ${CLIENT_TEST_SOURCES})
target_link_libraries(client_tests PRIVATE dem_cli GTest::gtest_main)
target_compile_options(client_tests PRIVATE -Wno-restrict)
gtest_discover_tests(client_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 60)

# The service with real processes on loopback, and the API from Python (Debian's
# python3-grpcio, hence /usr/bin/python3). One ctest entry per test class.
set(DEM_SERVICE_PY /usr/bin/python3)
foreach(entry service_test:SweepTest service_test:WorkerCrashTest service_test:LostLeaseTest
              service_test:DemdCrashTest
              service_test:ShutdownTest api_test:PythonClientTest api_test:BadRequestTest
              api_test:AuthTest api_test:TlsTest api_test:ConcurrencyTest
              report_test:ReportTest hostile_test:HostileTest
              python_client_test:PythonLibraryTest scene_test:SceneServiceTest
              terrain_test:TerrainTest)
  string(REPLACE ":" ";" parts ${entry})
  list(GET parts 0 file)
  list(GET parts 1 cls)
  add_test(NAME service.${cls}
           COMMAND ${DEM_SERVICE_PY} ${CMAKE_CURRENT_SOURCE_DIR}/service/${file}.py ${cls})
  set_tests_properties(service.${cls} PROPERTIES TIMEOUT 600
                       ENVIRONMENT "DEMSVC_BUILD=${PROJECT_BINARY_DIR}")
endforeach()

# `dem-worker --version` names the build, as result.json's engine_version does.
add_test(NAME worker.version COMMAND dem-worker --version)
set_tests_properties(worker.version PROPERTIES PASS_REGULAR_EXPRESSION "^dem-worker [0-9]+\\.[0-9]+\\.[0-9]+")

# The soak test's short version: 20 s of chaos (a worker SIGKILLed every 5 s, demd every 8 s)
# under submitting, watching, cancelling and downloading clients; nothing lost or duplicated.
add_test(NAME service.Soak
         COMMAND ${DEM_SERVICE_PY} ${CMAKE_CURRENT_SOURCE_DIR}/service/soak.py --seconds 20
                 --max-cases 12 --kill-worker-every 5 --kill-demd-every 8 --drain-seconds 240)
set_tests_properties(service.Soak PROPERTIES TIMEOUT 400
                     ENVIRONMENT "DEMSVC_BUILD=${PROJECT_BINARY_DIR}")

# The deployment files (compose, Kubernetes) against the code's flags, ports and names.
add_test(NAME deploy.manifests COMMAND ${DEM_SERVICE_PY} ${CMAKE_CURRENT_SOURCE_DIR}/deploy/manifests_test.py)
set_tests_properties(deploy.manifests PROPERTIES TIMEOUT 120
                     ENVIRONMENT "DEMSVC_BUILD=${PROJECT_BINARY_DIR}")

# Fuzz targets: replayed over their corpus here, fuzzed by tests/fuzz/run.sh.
add_subdirectory(fuzz)
