# The tools themselves (their parameter tables and bodies), so the mains stay thin; the
# execution model they run in is CLI/ExecutionModel.

add_library(CurveFiducialTools STATIC cfrRegistrationTool.cxx cfrRegistrationFailures.cxx cfrRegistrationReturns.cxx cfrRegistrationOutput.cxx cfrFileOutputs.cxx cfrRobotOutputs.cxx cfrPhantomTool.cxx)
target_link_libraries(CurveFiducialTools PUBLIC CurveFiducialCLICommon CurveFiducialRegistration CurveFiducialOpenIGTLink)
target_include_directories(CurveFiducialTools PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
