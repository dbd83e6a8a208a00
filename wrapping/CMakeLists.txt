# ITK Python wrapping of the module's ITK-layer classes (one .wrap per class header). Used
# only when this module is built inside an ITK configured with ITK_WRAP_PYTHON; Debian's ITK
# is not, so this is not exercised by our build or tests. The numerical core (namespace cfr,
# Eigen types) is not wrapped: ITK's wrapping does not carry Eigen types.
itk_wrap_module(CurveFiducialRegistration)
itk_auto_load_submodules()
itk_end_wrap_module()
