# The numerical core: curves, patterns and their files, solvers. No images, no ITK
# libraries; only ITK's bundled Eigen headers (one Eigen per binary).
set(CurveFiducialCore_SRCS
  cfrGeometry.cxx
  cfrFileUtilities.cxx
  cfrFiducialCurve.cxx
  cfrFiducialPattern.cxx
  cfrPatternFile.cxx
  cfrAbsoluteOrientation.cxx
  cfrPaperAlgorithms.cxx
  cfrCrossingModel.cxx
  cfrCramerRao.cxx
  cfrPoseRefinement.cxx
  cfrDistanceTriangle.cxx
  cfrTracks.cxx
  cfrSearchBudget.cxx
  cfrCorrespondenceSearch.cxx
  cfrVerdict.cxx
  cfrScaleCheck.cxx
  cfrRobustSolver.cxx
  cfrPoseSolver.cxx
  cfrPointsFile.cxx
  cfrRegistrationReport.cxx
  cfrOrientationChoice.cxx
  )
add_library(CurveFiducialCore ${CurveFiducialCore_SRCS})
target_include_directories(CurveFiducialCore PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/CurveFiducialRegistration>
  ${ITKEigen3_INCLUDE_DIRS})
target_link_libraries(CurveFiducialCore PUBLIC ${ITKEigen3_LIBRARIES})
target_link_libraries(CurveFiducialCore PRIVATE $<BUILD_INTERFACE:nlohmann_json::nlohmann_json>)
set_target_properties(CurveFiducialCore PROPERTIES POSITION_INDEPENDENT_CODE ON)

install(TARGETS CurveFiducialCore EXPORT CurveFiducialRegistrationTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# The ITK layer: image and transform IO, candidate detection, the registration filter, the
# phantom generator, the QC pictures.
set(CurveFiducialRegistration_SRCS
  itkCurveFiducialImageIO.cxx
  itkFiducialCandidateSet.cxx
  itkCurveFiducialRegistrationFilter.cxx
  itkCurveFiducialPhantomGenerator.cxx
  itkCurveFiducialQCPicture.cxx
  )
add_library(CurveFiducialRegistration ${CurveFiducialRegistration_SRCS})
target_include_directories(CurveFiducialRegistration PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/CurveFiducialRegistration>)
target_link_libraries(CurveFiducialRegistration PUBLIC CurveFiducialCore ${ITK_LIBRARIES})
target_link_libraries(CurveFiducialRegistration PRIVATE $<BUILD_INTERFACE:nlohmann_json::nlohmann_json>)
set_target_properties(CurveFiducialRegistration PROPERTIES POSITION_INDEPENDENT_CODE ON)

install(TARGETS CurveFiducialRegistration EXPORT CurveFiducialRegistrationTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
