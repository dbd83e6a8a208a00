# The tool: its parameter table, the request, one call of the library's registration, the outcome
# printed (a library, so that tests can run it in process); the demo apart.
add_library(CurveFiducialRegistrationTool STATIC cfrRegistrationTool.cxx cfrRegistrationFailures.cxx)
target_link_libraries(CurveFiducialRegistrationTool PUBLIC CurveFiducialToolOutputs)
target_include_directories(CurveFiducialRegistrationTool PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

add_executable(CurveFiducialRegistrationCLI CurveFiducialRegistration.cxx cfrRegistrationDemo.cxx)
# The file name Slicer and users see; no dot in it (Slicer CLI rule).
set_target_properties(CurveFiducialRegistrationCLI PROPERTIES OUTPUT_NAME CurveFiducialRegistration
  RUNTIME_OUTPUT_DIRECTORY ${CFR_CLI_OUTPUT_DIRECTORY})
target_link_libraries(CurveFiducialRegistrationCLI PRIVATE CurveFiducialRegistrationTool)
install(TARGETS CurveFiducialRegistrationCLI RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

if(CFR_BUILD_TESTING)
  # The tools end to end: one script per scenario (Testing/*.sh).
  add_executable(cfrCompareTransforms Testing/cfrCompareTransforms.cxx)
  target_link_libraries(cfrCompareTransforms PRIVATE ${ITK_LIBRARIES})
  # A robot's OpenIGTLink server for robot.sh, and the BRP robot's calibration phase, both
  # reading the wire from the specification (Testing/cfrIGTLTestWire.h), not the sender's library.
  add_executable(cfrIGTLReceiver Testing/cfrIGTLReceiver.cxx)
  add_executable(cfrBRPRobotSimulator Testing/cfrBRPRobotSimulator.cxx)
  find_program(CFR_XMLLINT xmllint)
  set(scenarios demo dicom points errors trust resample)
  if(CFR_DCMODIFY)
    list(APPEND scenarios damaged) # damaged DICOM series, outputs that are inputs
    list(APPEND scenarios kept) # the volume kept as the slices stream, the float fallback
  endif()
  # xml and slicer read the XML as 3D Slicer does, with Testing/slicer_cli.py.
  find_package(Python3 COMPONENTS Interpreter)
  if(CFR_XMLLINT AND Python3_Interpreter_FOUND)
    list(APPEND scenarios xml slicer robot)
  else()
    message(WARNING "xmllint (libxml2-utils) or python3 not found: the --xml and Slicer command-line tests are skipped")
  endif()
  set(CFR_ZFRAME_IMAGE "${PROJECT_SOURCE_DIR}/../shared/data/zframe/CoverTemplateMasked.nrrd" CACHE FILEPATH
    "The real Z-frame MR image (data/zframe/ of the shared directory)")
  if(EXISTS "${CFR_ZFRAME_IMAGE}")
    list(APPEND scenarios zframe)
  endif()
  set(cli_environment "REG=$<TARGET_FILE:CurveFiducialRegistrationCLI>;PHANTOM=$<TARGET_FILE:CurveFiducialPhantom>;COMPARE=$<TARGET_FILE:cfrCompareTransforms>;RECEIVER=$<TARGET_FILE:cfrIGTLReceiver>;BRPROBOT=$<TARGET_FILE:cfrBRPRobotSimulator>;DCIODVFY=${CFR_DCIODVFY};DCMDUMP=${CFR_DCMDUMP};DCMODIFY=${CFR_DCMODIFY};ZFRAME=${CFR_ZFRAME_IMAGE}")
  # CLI.<name>: Testing/<script>.sh with the tools, a scratch directory and the extra environment entries given.
  function(cfr_cli_test name script timeout)
    add_test(NAME CLI.${name} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/Testing/${script}.sh)
    set(environment ${cli_environment} ${ARGN} WORK=${CMAKE_CURRENT_BINARY_DIR}/Testing/${name})
    set_tests_properties(CLI.${name} PROPERTIES TIMEOUT ${timeout} ENVIRONMENT "${environment}")
  endfunction()
  foreach(scenario ${scenarios})
    cfr_cli_test(${scenario} ${scenario} 300)
  endforeach()
  # Run apart: the 400-slice Leksell phantom with its rods and without; the frameless volumes
  # with 8 blobs and with 15, 25, 40 (where each of the nine runs may take a minute when the
  # search cannot end). CLI.leksell: about 20 s of CPU with zframe-z003's refusal (11 s of it;
  # 95 and 60 s before PredictCrossings skipped far planes), several times that under the sanitizers.
  cfr_cli_test(leksell leksell 900 LEKSELL_PART=rods)
  cfr_cli_test(leksell_norods leksell 300 LEKSELL_PART=norods)
  # 140 slices without rods: no frame found (about 11 s of CPU, phantom included; 30 s on a busy machine).
  cfr_cli_test(leksell_norods140 leksell 300 LEKSELL_PART=norods140)
  # Eight more poses and streak counts of the Leksell phantom (seeds 2, 6, 8, 9 once ended
  # "ambiguous" among partial poses 212 mm off: seeds must not be chosen by track length alone).
  cfr_cli_test(leksell_poses leksell 900 LEKSELL_PART=poses)
  # The 400-slice Leksell runs and the nine frameless volumes take minutes of CPU; under the
  # sanitizers (10-20x slower) they would take most of CI's hour, so scripts/sanitize.sh leaves
  # the "heavy" label out: the same search runs there in lighter tests (the Leksell volume at the
  # points level, CLI.frameless's 8 blobs).
  set_tests_properties(CLI.leksell CLI.leksell_norods CLI.leksell_norods140 CLI.leksell_poses PROPERTIES LABELS heavy)
  # BRW CT phantoms: 2 volumes of 320 x 320 x 40 voxels, 6 registrations (about 10 s of CPU).
  cfr_cli_test(brw brw 900)
  cfr_cli_test(frameless frameless 300 FRAMELESS_BLOBS=8)
  cfr_cli_test(frameless_many frameless 900 "FRAMELESS_BLOBS=15 25 40")
  set_tests_properties(CLI.frameless_many PROPERTIES LABELS heavy)
endif()
