# What the tools share: the outputs a registration is handed on by, each an object of one
# interface (cfrRegistrationOutput.h), and the return parameters derived from their list.
add_library(CurveFiducialToolOutputs STATIC
  cfrRegistrationOutput.cxx cfrFileOutputs.cxx cfrRobotOutputs.cxx cfrRegistrationReturns.cxx)
target_link_libraries(CurveFiducialToolOutputs PUBLIC CurveFiducialCLICommon CurveFiducialRegistration CurveFiducialOpenIGTLink)
target_include_directories(CurveFiducialToolOutputs PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
