# The numerical core: curves, patterns and their files, solvers. No images, no ITK
# libraries; only ITK's bundled Eigen headers (one Eigen per binary).
set(CurveFiducialCore_SRCS
  cfrGeometry.cxx
  cfrOrientedBox.cxx
  cfrFileUtilities.cxx
  cfrFiducialCurve.cxx
  cfrFiducialPattern.cxx
  cfrPatternSymmetry.cxx
  cfrPatternFile.cxx
  cfrAbsoluteOrientation.cxx
  cfrPaperAlgorithms.cxx
  cfrCrossingModel.cxx
  cfrCrossingBias.cxx
  cfrCramerRao.cxx
  cfrPoseRefinement.cxx
  cfrDistanceTriangle.cxx
  cfrTracks.cxx
  cfrSearchBudget.cxx
  cfrCorrespondenceSearch.cxx
  cfrVerdict.cxx
  cfrScaleCheck.cxx
  cfrErrorModel.cxx
  cfrSplitTest.cxx
  cfrPoseAssessment.cxx
  cfrRobustExplanation.cxx
  cfrRobustSearch.cxx
  cfrRobustTwins.cxx
  cfrRobustRanking.cxx
  cfrRobustResult.cxx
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

# The ITK layer: image files, transform files, the candidates, the registration filter, the
# phantom generator, the QC pictures. The templates (the detector, the composite image
# registration filter, the robot-frame resampler) are header-only, in include/.
set(CurveFiducialRegistration_SRCS
  itkCurveFiducialImageFile.cxx
  itkCurveFiducialInputKind.cxx
  itkCurveFiducialImageFileRegistration.cxx
  itkResampledGridCheck.cxx
  itkCurveFiducialTransformFile.cxx
  itkDicomFileStructure.cxx
  itkDicomTransferSyntax.cxx
  itkDicomCodestreamCheck.cxx
  itkDicomGdcmProbe.cxx
  itkDicomHeaderCheck.cxx
  itkDicomSeriesScan.cxx
  itkDicomEnhancedImage.cxx
  itkDicomStudyFolder.cxx
  itkDicomSeriesPixels.cxx
  itkDicomSeriesVolumeKeeper.cxx
  itkSliceGeometry.cxx
  itkFiducialCandidateSet.cxx
  itkCurveFiducialRegistrationFilter.cxx
  itkCurveFiducialPhantomGenerator.cxx
  itkCurveFiducialPhantomScene.cxx
  itkCurveFiducialPhantomDistractors.cxx
  itkCurveFiducialPhantomSliceRenderer.cxx
  itkCurveFiducialPhantomTruth.cxx
  itkCurveFiducialQCPicture.cxx
  itkStreamedImageFileWriter.cxx
  itkDicomSeriesReference.cxx
  itkSpatialRegistrationObjectWriter.cxx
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

# The OpenIGTLink sender: a library of its own, so that only what sends to a robot links
# OpenIGTLink (its header does not include OpenIGTLink's).
# The wire (itkOpenIGTLinkWire) and the BRP robot's session are its private parts.
add_library(CurveFiducialOpenIGTLink itkOpenIGTLinkTransformSender.cxx itkOpenIGTLinkWire.cxx
  itkBRPCalibrationSession.cxx itkBRPRobotConnection.cxx)
target_include_directories(CurveFiducialOpenIGTLink PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/CurveFiducialRegistration>)
target_include_directories(CurveFiducialOpenIGTLink PRIVATE ${OpenIGTLink_INCLUDE_DIRS})
target_link_libraries(CurveFiducialOpenIGTLink PUBLIC ${ITK_LIBRARIES} PRIVATE ${CFR_OPENIGTLINK_LIBRARY})
set_target_properties(CurveFiducialOpenIGTLink PROPERTIES POSITION_INDEPENDENT_CODE ON)

install(TARGETS CurveFiducialOpenIGTLink EXPORT CurveFiducialRegistrationTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
