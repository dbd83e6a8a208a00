# Command-line tools that are also 3D Slicer CLI modules: one folder each under CLI/.
# They are built into one directory, which can be added to Slicer's module paths
# (docs/slicer.md): Slicer runs every executable there with --xml.
set(CFR_CLI_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/cli-modules)
add_subdirectory(CLI/ExecutionModel)
add_subdirectory(CLI/Common)
add_subdirectory(CLI/CurveFiducialRegistration)
add_subdirectory(CLI/CurveFiducialPhantom)
add_subdirectory(CLI/CurveFiducialRegistrationServer)
