# Small programs that show the library in use.
add_executable(PaperExperiments PaperExperiments.cxx)
target_link_libraries(PaperExperiments PRIVATE CurveFiducialCore)

add_executable(ResampleIntoRobotFrame ResampleIntoRobotFrame.cxx)
target_link_libraries(ResampleIntoRobotFrame PRIVATE CurveFiducialRegistration)

if(CFR_BUILD_TESTING)
  # The example end to end on phantoms (a volume file and a DICOM series).
  add_test(NAME Example.ResampleIntoRobotFrame COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/ResampleIntoRobotFrameTest.sh
    $<TARGET_FILE:CurveFiducialPhantom> $<TARGET_FILE:ResampleIntoRobotFrame> ${CMAKE_CURRENT_BINARY_DIR}/Testing)
  set_tests_properties(Example.ResampleIntoRobotFrame PROPERTIES TIMEOUT 300)
endif()
