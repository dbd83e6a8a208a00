# The fuzz targets (test/fuzz/README.md). In every build, each target's replay program runs the
# checked-in seed corpus and every regression input (each crash the fuzzers found) once, under
# ctest. With CFR_BUILD_FUZZERS (clang: scripts/sanitize.sh turns it on), the libFuzzer programs
# too, which scripts/fuzz.sh runs for a bounded time.
option(CFR_BUILD_FUZZERS "Build the libFuzzer targets (needs clang)" OFF)

if(CFR_BUILD_FUZZERS)
  # Coverage guidance where the fuzzers look: the text parsers and the DICOM check. The rest of the
  # library (the solvers) stays uninstrumented, as fast as the sanitizers let the whole ctest run.
  set_source_files_properties(cfrFileUtilities.cxx cfrPatternFile.cxx cfrPointsFile.cxx cfrFiducialPattern.cxx
    cfrFiducialCurve.cxx cfrGeometry.cxx itkDicomFileStructure.cxx itkDicomHeaderCheck.cxx itkDicomSeriesScan.cxx
    itkDicomEnhancedImage.cxx itkDicomStudyFolder.cxx
    DIRECTORY ${PROJECT_SOURCE_DIR}/src PROPERTIES COMPILE_OPTIONS -fsanitize=fuzzer-no-link)
endif()

foreach(spec "cfrPatternFileFuzzer;pattern;CurveFiducialCore" "cfrPointsFileFuzzer;points;CurveFiducialCore"
             "itkDicomHeaderFuzzer;dicom;CurveFiducialRegistration")
  list(GET spec 0 target)
  list(GET spec 1 corpus)
  list(GET spec 2 library)
  add_executable(${target}Replay ${target}.cxx cfrFuzzReplayMain.cxx)
  target_link_libraries(${target}Replay PRIVATE ${library})
  add_test(NAME Fuzz.${corpus}.Replay COMMAND ${target}Replay
    ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${corpus} ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${corpus})
  if(CFR_BUILD_FUZZERS)
    add_executable(${target} ${target}.cxx)
    target_link_libraries(${target} PRIVATE ${library})
    target_compile_options(${target} PRIVATE -fsanitize=fuzzer)
    target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  endif()
endforeach()
