# The DICOM node: a Storage SCP that registers each series as it arrives, through the
# registration tool's own pipeline. Only it (and its tests) link DCMTK.
find_package(DCMTK CONFIG QUIET)
if(NOT DCMTK_FOUND)
  message(FATAL_ERROR "DCMTK not found: install libdcmtk-dev (bash scripts/setup.sh installs every package the build needs)")
endif()
find_package(Threads REQUIRED)

add_library(CurveFiducialRegistrationServerLib STATIC cfrServerSettings.cxx cfrSeriesTracker.cxx cfrStorageNode.cxx
  cfrServerTool.cxx cfrPacsOutput.cxx cfrRobotSession.cxx)
target_link_libraries(CurveFiducialRegistrationServerLib PUBLIC CurveFiducialRegistrationTool DCMTK::dcmnet
  DCMTK::dcmdata DCMTK::oflog DCMTK::ofstd Threads::Threads)
target_include_directories(CurveFiducialRegistrationServerLib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${DCMTK_INCLUDE_DIRS})

add_executable(CurveFiducialRegistrationServerCLI CurveFiducialRegistrationServer.cxx)
# The file name Slicer and users see; no dot in it (Slicer CLI rule).
set_target_properties(CurveFiducialRegistrationServerCLI PROPERTIES OUTPUT_NAME CurveFiducialRegistrationServer
  RUNTIME_OUTPUT_DIRECTORY ${CFR_CLI_OUTPUT_DIRECTORY})
target_link_libraries(CurveFiducialRegistrationServerCLI PRIVATE CurveFiducialRegistrationServerLib)
install(TARGETS CurveFiducialRegistrationServerCLI RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

if(CFR_BUILD_TESTING)
  # The node end to end with dcmtk's storescu as the scanner (Testing/server.sh, one scenario a
  # test); a missing storescu fails the tests, never skips them.
  find_program(CFR_STORESCU storescu)
  find_program(CFR_STORESCP storescp) # the PACS of the tests
  set(server_environment "SERVER=$<TARGET_FILE:CurveFiducialRegistrationServerCLI>;REG=$<TARGET_FILE:CurveFiducialRegistrationCLI>;PHANTOM=$<TARGET_FILE:CurveFiducialPhantom>;COMPARE=$<TARGET_FILE:cfrCompareTransforms>;RECEIVER=$<TARGET_FILE:cfrIGTLReceiver>;BRPROBOT=$<TARGET_FILE:cfrBRPRobotSimulator>;STORESCU=${CFR_STORESCU};STORESCP=${CFR_STORESCP};DCMODIFY=${CFR_DCMODIFY};DCMDUMP=${CFR_DCMDUMP}")
  foreach(part one concurrent abort sigterm writefail slices400 config robot robot_down robot_refused)
    add_test(NAME Server.${part} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/Testing/server.sh)
    set_tests_properties(Server.${part} PROPERTIES TIMEOUT 300 ENVIRONMENT
      "${server_environment};SERVER_PART=${part};WORK=${CMAKE_CURRENT_BINARY_DIR}/Testing/${part}")
  endforeach()
endif()
