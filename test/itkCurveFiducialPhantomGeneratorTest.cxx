/*=========================================================================
 *  CurveFiducialRegistration — tests of the phantom generator's truth files.
 *=========================================================================*/
#include "itkCurveFiducialTestUtilities.h"

#include "itkCurveFiducialPhantomGenerator.h"
#include "itkCurveFiducialTransformFile.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <fstream>

TEST(CurveFiducialPhantomGenerator, WritesItsTruthAsJsonAndAsAnITKTransform)
{
  auto                phantom = itk::CurveFiducialPhantomGenerator::New();
  cfr::RigidTransform imageFromDevice;
  imageFromDevice.R = Eigen::AngleAxisd(0.7, cfr::Vector3(1, -1, 2).normalized()).toRotationMatrix();
  imageFromDevice.b = cfr::Vector3(5, 6, -7);
  phantom->SetImageFromDevice(imageFromDevice);
  const std::string json = itk::testing::TempPath("truth.json"), tfm = itk::testing::TempPath("truth.tfm");
  phantom->WriteTruth(json, tfm);
  const cfr::RigidTransform back = itk::ReadRigidTransformFile(tfm);
  EXPECT_LT((back.Matrix() - imageFromDevice.Matrix()).norm(), 1e-9);
  std::ifstream  file(json);
  nlohmann::json j = nlohmann::json::parse(file);
  for (int i = 0; i < 4; ++i)
  {
    for (int k = 0; k < 4; ++k)
    {
      EXPECT_NEAR(j["image_from_device"][i][k].get<double>(), imageFromDevice.Matrix()(i, k), 1e-12);
      EXPECT_NEAR(j["device_from_image"][i][k].get<double>(), imageFromDevice.Inverse().Matrix()(i, k), 1e-12);
    }
  }
  EXPECT_EQ(j["pattern"], "paper");
}

namespace
{
using Generator = itk::CurveFiducialPhantomGenerator;

Generator::Pointer
StreakScene(Generator::Modality modality, unsigned streaks)
{
  auto phantom = Generator::New();
  phantom->SetPattern(cfr::FiducialPattern::LeksellG());
  phantom->SetModality(modality);
  phantom->SetSize({ { 96, 96, 60 } });
  phantom->SetSpacing(cfr::Vector3(1.0, 1.0, 1.0));
  phantom->SetTissue(true);
  phantom->SetDeviceBodyKind(Generator::DeviceBody::None); // tissue around the metal in MR too
  phantom->SetNumberOfStreakSources(streaks);
  phantom->SetSeed(5);
  if (modality == Generator::Modality::MR)
  {
    phantom->SetNoiseSigma(0); // the void exactly 0; CT keeps its noise (the same draws with and without streaks)
  }
  return phantom;
}

struct StreakSource
{
  cfr::Vector3 center;
  double       radius, halfSlab;
  int          bands;
};

std::vector<StreakSource>
StreakSources(const Generator * phantom)
{
  const std::string json = itk::testing::TempPath("streaks.json");
  phantom->WriteTruth(json);
  std::ifstream             file(json);
  const nlohmann::json      truth = nlohmann::json::parse(file);
  std::vector<StreakSource> sources;
  for (const auto & s : truth["streak_sources"])
  {
    const auto c = s["center_lps_mm"];
    sources.push_back({ cfr::Vector3(c[0], c[1], c[2]), s["radius_mm"], s["slab_half_thickness_mm"], s["bands"] });
  }
  return sources;
}
} // namespace

TEST(CurveFiducialPhantomGenerator, MetalStreaksCrossTheirSlicesInTheFirstThirdAndChangeNothingElse)
{
  using ImageType = itk::CurveFiducialImageType;
  for (const auto modality : { Generator::Modality::CT, Generator::Modality::MR })
  {
    const ImageType::Pointer        plain = StreakScene(modality, 0)->Generate();
    const auto                      streaked = StreakScene(modality, 3);
    const ImageType::Pointer        image = streaked->Generate();
    const std::vector<StreakSource> sources = StreakSources(streaked);
    ASSERT_EQ(sources.size(), 3u);
    const bool ct = modality == Generator::Modality::CT;
    int        slabSlices = 0;
    for (itk::IndexValueType k = 0; k < 60; ++k)
    {
      double brightest = 0, darkest = 0; // the streaks' change, away from the metal
      for (itk::IndexValueType j = 0; j < 96; ++j)
      {
        for (itk::IndexValueType i = 0; i < 96; ++i)
        {
          ImageType::PointType p;
          image->TransformIndexToPhysicalPoint(ImageType::IndexType{ { i, j, k } }, p);
          const cfr::Vector3 x(p[0], p[1], p[2]);
          bool               inSlab = false, inMetal = false, nearMetal = false;
          for (const StreakSource & s : sources)
          {
            inSlab = inSlab || std::abs(x[2] - s.center[2]) <= s.halfSlab;
            inMetal = inMetal || (x - s.center).norm() < s.radius - 1.0;
            nearMetal = nearMetal || (x - s.center).norm() < s.radius + 20.0;
          }
          const float a = plain->GetPixel({ { i, j, k } }), b = image->GetPixel({ { i, j, k } });
          if (inMetal)
          {
            EXPECT_TRUE(ct || b == 0) << "MR: the metal piece is a void, not " << b; // CT: metal plus bands
          }
          else if (!inSlab && !nearMetal)
          {
            ASSERT_EQ(a, b) << "voxel " << i << "," << j << "," << k << " changed far from every streak";
          }
          else if (inSlab && !nearMetal)
          {
            brightest = std::max(brightest, double(b - a));
            darkest = std::min(darkest, double(b - a));
          }
        }
      }
      bool slab = false;
      for (const StreakSource & s : sources)
      {
        const double z = image->GetOrigin()[2] + k;
        slab = slab || std::abs(z - s.center[2]) <= s.halfSlab;
      }
      if (slab)
      {
        ++slabSlices;
        EXPECT_LE(k, 20 + 3) << "a streak slab past the first third of the slices (and its half thickness)";
        EXPECT_GT(brightest, ct ? 100 : -1) << "slice " << k;
        EXPECT_LT(darkest, ct ? -100 : 1) << "slice " << k;
        if (!ct)
        {
          EXPECT_EQ(brightest, 0) << "MR: no bands";
          EXPECT_EQ(darkest, 0) << "MR: no bands";
        }
      }
    }
    EXPECT_GE(slabSlices, 3);
    for (const StreakSource & s : sources)
    {
      EXPECT_EQ(s.bands > 0, ct);
    }
  }
}

TEST(CurveFiducialPhantomGenerator, WithoutFiducialsOnlyTheTubesAreGone)
{
  using ImageType = itk::CurveFiducialImageType;
  const auto scene = [](bool fiducials) {
    auto phantom = Generator::New();
    phantom->SetPattern(cfr::FiducialPattern::LeksellG());
    phantom->SetSize({ { 112, 112, 24 } });
    phantom->SetSpacing(cfr::Vector3(2.0, 2.0, 6.0));
    phantom->SetTissue(true);
    phantom->SetNoiseSigma(0);
    phantom->SetFiducials(fiducials);
    return phantom->Generate();
  };
  const ImageType::Pointer with = scene(true), without = scene(false);
  float                    markers = 0, brightestWithout = -1e9f;
  std::size_t              changed = 0;
  const std::size_t        n = with->GetLargestPossibleRegion().GetNumberOfPixels();
  for (std::size_t i = 0; i < n; ++i)
  {
    const float a = with->GetBufferPointer()[i], b = without->GetBufferPointer()[i];
    brightestWithout = std::max(brightestWithout, b);
    markers = std::max(markers, a);
    if (a != b)
    {
      ++changed;
      ASSERT_GT(a, b) << "a tube replaced by something brighter than it, voxel " << i;
    }
  }
  EXPECT_GT(markers, 500.0f);          // the rods are there (partial volume: 2 mm rods, 2 x 2 x 6 mm voxels) ...
  EXPECT_LE(brightestWithout, 120.0f); // ... and gone: nothing brighter than the box's plastic
  EXPECT_GT(changed, 9u * 10u);        // every rod through several slices
  EXPECT_LT(changed, n / 100);         // and only the rods
}
