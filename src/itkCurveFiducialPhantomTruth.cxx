/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "itkCurveFiducialPhantomTruth.h"

#include "itkCurveFiducialPhantomDistractors.h"

#include "cfrFileUtilities.h"

#include "itkCurveFiducialTransformFile.h"

#include <nlohmann/json.hpp>

#include <iomanip>
#include <sstream>

namespace itk
{
namespace CurveFiducialPhantomDetail
{
namespace
{
[[noreturn]] void
Fail(const std::string & message)
{
  throw ExceptionObject(__FILE__, __LINE__, message, "CurveFiducialPhantomGenerator");
}

nlohmann::json
MatrixJson(const cfr::Matrix4 & m)
{
  nlohmann::json rows = nlohmann::json::array();
  for (int i = 0; i < 4; ++i)
  {
    rows.push_back({ m(i, 0), m(i, 1), m(i, 2), m(i, 3) });
  }
  return rows;
}

/** The grid: size, spacing, slice thickness, origin and direction (orthonormalised). */
void
PutGrid(const CurveFiducialPhantomGenerator & g, nlohmann::json & j)
{
  j["size"] = { g.GetSize()[0], g.GetSize()[1], g.GetSize()[2] };
  j["spacing_mm"] = { g.GetSpacing()[0], g.GetSpacing()[1], g.GetSpacing()[2] };
  j["slice_thickness_mm"] = g.GetSliceThickness() > 0 ? g.GetSliceThickness() : g.GetSpacing()[2];
  const cfr::Vector3 o = g.GetOrigin();
  j["origin_lps_mm"] = { o[0], o[1], o[2] };
  const cfr::Matrix3 D = cfr::NearestRotation(g.GetDirection());
  j["direction_columns"] = { { D(0, 0), D(1, 0), D(2, 0) },
                             { D(0, 1), D(1, 1), D(2, 1) },
                             { D(0, 2), D(1, 2), D(2, 2) } };
}

/** The metal pieces as the scene places them (from the seed, independent of the rest). */
nlohmann::json
StreakSourcesJson(const CurveFiducialPhantomGenerator & g)
{
  PhantomScene scene = SceneGrid(g);
  PlaceStreaks(g, scene);
  nlohmann::json sources = nlohmann::json::array();
  for (const MetalStreaks & m : scene.streaks)
  {
    sources.push_back({ { "center_lps_mm", { m.center[0], m.center[1], m.center[2] } },
                        { "radius_mm", m.radius },
                        { "slab_half_thickness_mm", m.halfSlab },
                        { "bands", m.bands.size() } });
  }
  return sources;
}
} // namespace

void
WritePhantomTruth(const CurveFiducialPhantomGenerator & g, const std::string & jsonPath,
                  const std::string & transformPath)
{
  using Modality = CurveFiducialPhantomGenerator::Modality;
  nlohmann::json j;
  j["description"] = "CurveFiducialRegistration phantom truth. x_image = image_from_device * x_device (LPS, mm).";
  j["pattern"] = g.GetPattern().GetName();
  j["tube_diameter_mm"] = g.GetPattern().GetTubeDiameter();
  j["modality"] = g.GetModality() == Modality::CT ? "CT" : "MR";
  PutGrid(g, j);
  j["noise_sigma"] = g.GetNoiseSigma();
  j["seed"] = g.GetSeed();
  j["tissue"] = g.GetTissue();
  j["fiducials"] = g.GetFiducials();
  j["streak_sources"] = StreakSourcesJson(g);
  j["image_from_device"] = MatrixJson(g.GetImageFromDevice().Matrix());
  j["device_from_image"] = MatrixJson(g.GetImageFromDevice().Inverse().Matrix());

  std::ostringstream text;
  text << std::setprecision(17) << j.dump(2) << "\n";
  try
  {
    cfr::WriteFileAtomically(jsonPath, text.str());
  }
  catch (const std::runtime_error & e)
  {
    Fail(std::string("cannot write the truth file: ") + e.what());
  }
  if (!transformPath.empty())
  {
    WriteRigidTransformFile(g.GetImageFromDevice(), transformPath);
  }
}
} // namespace CurveFiducialPhantomDetail
} // namespace itk
