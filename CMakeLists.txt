cmake_minimum_required(VERSION 3.16)
# C as well as C++: ITK's HDF5 module does not configure with CXX alone.
project(CurveFiducialRegistration VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(CFR_BUILD_TESTING "Build the tests" ON)
option(CFR_BUILD_BENCHMARKS "Build the benchmark programs (needs Google Benchmark)" ON)
option(CFR_BUILD_EXAMPLES "Build the examples" ON)

# The ITK components we use. Transform and image IO formats register only for the IO
# modules listed here, so every format a user may hand us is named.
set(CFR_ITK_COMPONENTS
  ITKCommon ITKEigen3 ITKTransform ITKImageGrid ITKImageIntensity ITKThresholding
  ITKConnectedComponents ITKLabelMap ITKImageStatistics ITKSmoothing
  ITKIOImageBase ITKIOGDCM ITKGDCM ITKIONRRD ITKIONIFTI ITKIOMeta ITKIOPNG
  ITKIOTransformBase ITKIOTransformInsightLegacy ITKIOTransformHDF5 ITKIOTransformMatlab ITKZLIB)
# ITK 5.2 cannot build an external module against an install tree, so we build as a plain
# CMake project that keeps the module layout (itk-module.cmake, include/, src/, test/).
find_package(ITK 5.2 REQUIRED COMPONENTS ${CFR_ITK_COMPONENTS})
include(${ITK_USE_FILE})
find_package(nlohmann_json 3 REQUIRED)
# OpenIGTLink (Debian's libopenigtlink-dev) for the robot sender. Its CMake config sets
# variables, not targets; its "required" flags (-ftemplate-depth-50) are for building it, not
# for using it, and would break ITK's headers, so only its include directory and library are used.
find_package(OpenIGTLink REQUIRED NO_MODULE)
find_library(CFR_OPENIGTLINK_LIBRARY NAMES ${OpenIGTLink_LIBRARIES} HINTS ${OpenIGTLink_LIBRARY_DIRS})
if(NOT CFR_OPENIGTLINK_LIBRARY)
  message(FATAL_ERROR "OpenIGTLink's library not found in ${OpenIGTLink_LIBRARY_DIRS}: install libopenigtlink-dev")
endif()

include(GNUInstallDirs)
# Every program in one folder: the CLIs there are what 3D Slicer's module path points at.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
set(CFR_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/CurveFiducialRegistration)

if(CFR_BUILD_TESTING)
  enable_testing()
  # DICOM tools for the registration object's and the damaged input's tests (dicom3tools, dcmtk): found here, for
  # the ITK tests and the tools' tests alike.
  find_program(CFR_DCIODVFY dciodvfy)
  find_program(CFR_DCMDUMP dcmdump)
  find_program(CFR_DCMODIFY dcmodify) # damages DICOM files for the tools' tests
  foreach(tool CFR_DCIODVFY CFR_DCMDUMP CFR_DCMODIFY)
    if(NOT ${tool})
      message(WARNING "${tool}: not found (dicom3tools, dcmtk): the registration object's checks by it are skipped")
      set(${tool} "")
    endif()
  endforeach()
endif()
add_subdirectory(src)
add_subdirectory(Modules)
if(CFR_BUILD_EXAMPLES)
  add_subdirectory(Examples)
endif()
if(CFR_BUILD_TESTING)
  add_subdirectory(test)
endif()
# Python wrapping needs an ITK built with it (Debian's is not): see wrapping/CMakeLists.txt.
if(ITK_WRAP_PYTHON AND COMMAND itk_wrap_module)
  add_subdirectory(wrapping)
endif()

# A CMake package, so another project can find_package(CurveFiducialRegistration).
include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/CurveFiducialRegistrationConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/CurveFiducialRegistrationConfig.cmake
  INSTALL_DESTINATION ${CFR_INSTALL_CMAKEDIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/CurveFiducialRegistrationConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES
  ${CMAKE_CURRENT_BINARY_DIR}/CurveFiducialRegistrationConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/CurveFiducialRegistrationConfigVersion.cmake
  DESTINATION ${CFR_INSTALL_CMAKEDIR})
install(EXPORT CurveFiducialRegistrationTargets NAMESPACE CurveFiducialRegistration::
  DESTINATION ${CFR_INSTALL_CMAKEDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/CurveFiducialRegistration)
