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

# The DICOM seeds in every transfer syntax GDCM decodes (JPEG, JPEG-LS, JPEG 2000, RLE, big endian,
# deflated), made from a checked-in phantom slice by gdcmconv and dcmtk at build time, into
# seeds/dicom/ of this build directory (scripts/fuzz.sh and the replay take them from there).
set(CFR_CODEC_SEEDS ${CMAKE_CURRENT_BINARY_DIR}/seeds/dicom)
add_custom_command(OUTPUT ${CFR_CODEC_SEEDS}/jpeg-baseline.dcm
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/make-codec-seeds.sh ${CMAKE_CURRENT_SOURCE_DIR}/corpus/dicom/ct-explicit.dcm
    ${CFR_CODEC_SEEDS}
  DEPENDS make-codec-seeds.sh corpus/dicom/ct-explicit.dcm
  COMMENT "The DICOM fuzzer's seeds in every transfer syntax")
add_custom_target(cfrDicomCodecSeeds ALL DEPENDS ${CFR_CODEC_SEEDS}/jpeg-baseline.dcm)

foreach(spec "cfrPatternFileFuzzer;pattern;CurveFiducialCore" "cfrPointsFileFuzzer;points;CurveFiducialCore"
             "itkDicomHeaderFuzzer;dicom;CurveFiducialRegistration")
  list(GET spec 0 target)
  list(GET spec 1 corpus)
  list(GET spec 2 library)
  add_executable(${target}Replay ${target}.cxx cfrFuzzReplayMain.cxx)
  target_link_libraries(${target}Replay PRIVATE ${library})
  set(generated)
  if(corpus STREQUAL "dicom")
    set(generated ${CFR_CODEC_SEEDS})
    add_dependencies(${target}Replay cfrDicomCodecSeeds)
  endif()
  add_test(NAME Fuzz.${corpus}.Replay COMMAND ${target}Replay
    ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${corpus} ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${corpus} ${generated})
  if(CFR_BUILD_FUZZERS)
    add_executable(${target} ${target}.cxx)
    target_link_libraries(${target} PRIVATE ${library})
    target_compile_options(${target} PRIVATE -fsanitize=fuzzer)
    target_link_options(${target} PRIVATE -fsanitize=fuzzer)
    if(corpus STREQUAL "dicom")
      add_dependencies(${target} cfrDicomCodecSeeds)
    endif()
  endif()
endforeach()
