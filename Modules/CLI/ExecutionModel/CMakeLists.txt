# The tools' execution model, apart from any tool (SlicerExecutionModel's part in 3D Slicer): the
# parameter table (parser, --help and Slicer XML from one description), exit codes and ToolError,
# RunTool and the return parameters, progress reporting.
add_library(CurveFiducialCLICommon STATIC
  cfrParameterTable.cxx
  cfrArguments.cxx
  cfrArgumentParser.cxx
  cfrSlicerXml.cxx
  cfrUsage.cxx
  cfrReturnValues.cxx
  cfrCommandLine.cxx
  cfrProgressReporter.cxx
  )
target_include_directories(CurveFiducialCLICommon PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(CurveFiducialCLICommon PUBLIC CurveFiducialCore ${ITKCommon_LIBRARIES})
target_compile_definitions(CurveFiducialCLICommon PUBLIC CFR_VERSION="${PROJECT_VERSION}")
