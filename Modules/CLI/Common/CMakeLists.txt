# Tool support shared by the CLIs: the parameter table (parser, --help and Slicer XML from one
# description), exit codes, progress reporting; and the tools themselves, so the mains stay thin.
add_library(CurveFiducialCLICommon STATIC cfrCommandLine.cxx cfrProgressReporter.cxx)
target_include_directories(CurveFiducialCLICommon PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(CurveFiducialCLICommon PUBLIC CurveFiducialCore ${ITKCommon_LIBRARIES})
target_compile_definitions(CurveFiducialCLICommon PUBLIC CFR_VERSION="${PROJECT_VERSION}")

add_library(CurveFiducialTools STATIC cfrRegistrationTool.cxx cfrRegistrationFailures.cxx cfrRegistrationReturns.cxx cfrRobotOutputs.cxx cfrPhantomTool.cxx)
target_link_libraries(CurveFiducialTools PUBLIC CurveFiducialCLICommon CurveFiducialRegistration CurveFiducialOpenIGTLink)
