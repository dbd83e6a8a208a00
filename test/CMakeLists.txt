find_package(GTest REQUIRED)
include(GoogleTest)

# One test executable per layer: heavy translation units make many small ones slow to build.
add_executable(CurveFiducialCoreTests
  cfrGeometryTest.cxx
  cfrEnumNamesTest.cxx
  cfrOrientedBoxTest.cxx
  cfrFileUtilitiesTest.cxx
  cfrFiducialPatternTest.cxx
  cfrPatternSymmetryTest.cxx
  cfrSymmetricPosesTest.cxx
  cfrPatternFileTest.cxx
  cfrAbsoluteOrientationTest.cxx
  cfrPaperAlgorithmsTest.cxx
  cfrPointsFileTest.cxx
  cfrRegistrationReportTest.cxx
  cfrOrientationChoiceTest.cxx
  cfrRobustSolverTest.cxx
  cfrTracksTest.cxx
  cfrSearchTest.cxx
  cfrVerdictTest.cxx
  cfrScaleCheckTest.cxx
  cfrErrorModelTest.cxx
  cfrRankSelectionTest.cxx
  cfrCrossingBiasTest.cxx
  )
target_link_libraries(CurveFiducialCoreTests PRIVATE CurveFiducialCore GTest::gtest_main nlohmann_json::nlohmann_json)
target_compile_definitions(CurveFiducialCoreTests PRIVATE
  CFR_SOURCE_DIR="${PROJECT_SOURCE_DIR}" CFR_TEST_TEMP="${CMAKE_CURRENT_BINARY_DIR}/tmp")
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/tmp)
gtest_discover_tests(CurveFiducialCoreTests DISCOVERY_TIMEOUT 60)

# The tools' parameter table: parser, Slicer XML, return parameters.
add_executable(CurveFiducialCLITests cfrCommandLineTest.cxx)
target_link_libraries(CurveFiducialCLITests PRIVATE CurveFiducialCLICommon GTest::gtest_main)
target_compile_definitions(CurveFiducialCLITests PRIVATE CFR_TEST_TEMP="${CMAKE_CURRENT_BINARY_DIR}/tmp")
gtest_discover_tests(CurveFiducialCLITests DISCOVERY_TIMEOUT 60)

# The registration tool's outputs as one list: a new output registered in it is checked, written and reported.
add_executable(CurveFiducialToolTests cfrRegistrationOutputTest.cxx cfrRegistrationRefusalTest.cxx)
target_link_libraries(CurveFiducialToolTests PRIVATE CurveFiducialRegistrationTool CurveFiducialPhantomTool GTest::gtest_main)
target_compile_definitions(CurveFiducialToolTests PRIVATE CFR_TEST_TEMP="${CMAKE_CURRENT_BINARY_DIR}/tmp")
gtest_discover_tests(CurveFiducialToolTests DISCOVERY_TIMEOUT 60)

if(CFR_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  # Benchmarks: built, not run by ctest (they time, and tests never assert times).
  add_executable(CurveFiducialBenchmarks
    cfrBenchmarkMain.cxx
    cfrPaperAlgorithmsBenchmark.cxx
    cfrRobustSolverBenchmark.cxx
    )
  target_link_libraries(CurveFiducialBenchmarks PRIVATE CurveFiducialCore benchmark::benchmark)
endif()

# The installed package works for another project (find_package + link + run).
# (With this build's compilers and flags: a sanitizer build's library needs them in its users too.)
add_test(NAME InstallAndConsume COMMAND ${CMAKE_COMMAND}
  -DBUILD_DIR=${PROJECT_BINARY_DIR} -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer
  -DC_COMPILER=${CMAKE_C_COMPILER} -DCXX_COMPILER=${CMAKE_CXX_COMPILER} "-DCXX_FLAGS=${CMAKE_CXX_FLAGS}"
  "-DLINKER_FLAGS=${CMAKE_EXE_LINKER_FLAGS}"
  -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/RunConsumer.cmake)
set_tests_properties(InstallAndConsume PROPERTIES TIMEOUT 600)

# The ITK layer's tests. The real Z-frame image lives in the shared data beside the clone.
set(CFR_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared" CACHE PATH
  "The shared directory holding data/zframe/CoverTemplateMasked.nrrd")
# The tool's refusals are tested on the real Z-frame image and the example patterns.
target_compile_definitions(CurveFiducialToolTests PRIVATE CFR_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  CFR_SHARED_DIR="${CFR_SHARED_DIR}")
add_executable(CurveFiducialITKTests
  itkCurveFiducialImageFileTest.cxx
  itkCurveFiducialTransformFileTest.cxx
  itkCurveFiducialPhantomGeneratorTest.cxx
  itkDicomHeaderCheckTest.cxx
  itkSliceGeometryTest.cxx
  itkDicomSeriesReadTest.cxx
  itkDicomSeriesPixelsTest.cxx
  itkDicomEnhancedImageTest.cxx
  itkDicomTransferSyntaxTest.cxx
  itkFirstTouchMemoryTest.cxx
  itkFiducialCandidateDetectorTest.cxx
  itkFiducialCandidateSourceTest.cxx
  itkCurveFiducialQCPictureTest.cxx
  itkCurveFiducialRegistrationTest.cxx
  itkCurveFiducialImageRegistrationFilterTest.cxx
  itkCurveFiducialImageFileRegistrationTest.cxx
  itkStreamedImageFileWriterTest.cxx
  itkResampleIntoRobotFrameInputGridTest.cxx
  itkOpenIGTLinkTransformSenderTest.cxx
  itkSpatialRegistrationObjectWriterTest.cxx
  itkZFrameZ003AxesTest.cxx
  itkErrorModelTest.cxx
  itkCrossingBiasTest.cxx
  )
target_link_libraries(CurveFiducialITKTests PRIVATE CurveFiducialRegistration CurveFiducialOpenIGTLink GTest::gtest_main
  nlohmann_json::nlohmann_json ${CFR_OPENIGTLINK_LIBRARY})
# The sender's test runs a robot server of OpenIGTLink's own library.
target_include_directories(CurveFiducialITKTests PRIVATE ${OpenIGTLink_INCLUDE_DIRS})
# CFR_DCIODVFY, CFR_DCMDUMP: the DICOM checkers (top-level CMakeLists.txt).
target_compile_definitions(CurveFiducialITKTests PRIVATE
  CFR_SOURCE_DIR="${PROJECT_SOURCE_DIR}" CFR_TEST_TEMP="${CMAKE_CURRENT_BINARY_DIR}/tmp"
  CFR_SHARED_DIR="${CFR_SHARED_DIR}" CFR_DCIODVFY="${CFR_DCIODVFY}" CFR_DCMDUMP="${CFR_DCMDUMP}")
gtest_discover_tests(CurveFiducialITKTests DISCOVERY_TIMEOUT 60)

# Programs to run by hand, not by ctest (with the benchmarks: the sanitizer build leaves them out).
if(CFR_BUILD_BENCHMARKS)
  # The pipeline's stages timed on a large CT phantom.
  add_executable(CurveFiducialPipelineBenchmark itkPipelineBenchmark.cxx)
  target_link_libraries(CurveFiducialPipelineBenchmark PRIVATE CurveFiducialRegistration)
  target_compile_definitions(CurveFiducialPipelineBenchmark PRIVATE CFR_TEST_TEMP="${CMAKE_CURRENT_BINARY_DIR}/tmp"
    CFR_TOOL_PATH="$<TARGET_FILE:CurveFiducialRegistrationCLI>")
  # The crossing-bias study at full size: many phantoms of both modalities (minutes).
  add_executable(CurveFiducialCrossingBiasStudy itkCrossingBiasStudy.cxx)
  target_link_libraries(CurveFiducialCrossingBiasStudy PRIVATE CurveFiducialRegistration)
  target_compile_definitions(CurveFiducialCrossingBiasStudy PRIVATE CFR_TEST_TEMP="${CMAKE_CURRENT_BINARY_DIR}/tmp")
  # The Monte Carlo figures of the robust solver (minutes).
  add_executable(CurveFiducialMonteCarlo cfrSolverMonteCarlo.cxx)
  target_link_libraries(CurveFiducialMonteCarlo PRIVATE CurveFiducialCore)
endif()

# The fuzz targets: their seeds and regression inputs replayed here; libFuzzer builds optional.
add_subdirectory(fuzz)
