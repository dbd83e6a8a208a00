/*=========================================================================
 *  CurveFiducialRegistration — the robot-frame grid (the input's spacing, its footprint, a
 *  clip box) and the volume written slab by slab: the same voxels as in memory, read back by
 *  ITK, in every compression; pieces, not the whole grid; no file when writing fails.
 *=========================================================================*/
#include "itkCurveFiducialTestUtilities.h"

#include "itkCurveFiducialTransformFile.h"
#include "itkImageFileReader.h"
#include "itkImageRegionConstIterator.h"
#include "itkLinearInterpolateImageFunction.h"
#include "itkResampleIntoRobotFrameImageFilter.h"
#include "itkStreamedImageFileWriter.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <vector>

namespace
{
using ShortImage = itk::Image<short, 3>;
using FloatImage = itk::Image<float, 3>;
using GridAxes = itk::ResampleIntoRobotFrameImageFilterEnums::GridAxes;

/** A small anisotropic image (0.6 × 0.7 × 2 mm) of distinct values, oblique. */
template <typename TImage>
typename TImage::Pointer
TestVolume()
{
  auto                        image = TImage::New();
  typename TImage::SizeType   size = { { 40, 30, 12 } };
  typename TImage::RegionType region(size);
  image->SetRegions(region);
  image->Allocate();
  typename TImage::SpacingType spacing;
  spacing[0] = 0.6;
  spacing[1] = 0.7;
  spacing[2] = 2.0;
  image->SetSpacing(spacing);
  typename TImage::PointType origin;
  origin[0] = -12;
  origin[1] = 5;
  origin[2] = 30;
  image->SetOrigin(origin);
  typename TImage::DirectionType direction;
  const cfr::Matrix3             R = itk::testing::TiltRoll(0.2, 0.4, 1.0);
  for (unsigned i = 0; i < 3; ++i)
  {
    for (unsigned j = 0; j < 3; ++j)
    {
      direction[i][j] = R(i, j);
    }
  }
  image->SetDirection(direction);
  std::size_t k = 0;
  for (auto * p = image->GetBufferPointer(); p != image->GetBufferPointer() + region.GetNumberOfPixels(); ++p, ++k)
  {
    *p = static_cast<typename TImage::PixelType>(int(k * 7919 % 4001) - 1000);
  }
  return image;
}

cfr::RigidTransform
SomeImageFromRobot()
{
  cfr::RigidTransform t;
  t.R = itk::testing::TiltRoll(0.3, 2.0, 0.7);
  t.b = cfr::Vector3(3, -8, 40);
  return t;
}

template <typename TImage>
typename TImage::Pointer
ReadBack(const std::string & path)
{
  auto reader = itk::ImageFileReader<TImage>::New();
  reader->SetFileName(path);
  reader->Update();
  typename TImage::Pointer out = reader->GetOutput();
  return out;
}

template <typename TImage>
void
ExpectSameImage(const TImage * a, const TImage * b, const std::string & what)
{
  ASSERT_EQ(a->GetLargestPossibleRegion().GetSize(), b->GetLargestPossibleRegion().GetSize()) << what;
  for (unsigned d = 0; d < 3; ++d)
  {
    EXPECT_NEAR(a->GetOrigin()[d], b->GetOrigin()[d], 1e-5) << what; // NIfTI keeps 32-bit floats
    EXPECT_NEAR(a->GetSpacing()[d], b->GetSpacing()[d], 1e-6) << what;
    for (unsigned e = 0; e < 3; ++e)
    {
      EXPECT_NEAR(a->GetDirection()[d][e], b->GetDirection()[d][e], 1e-6) << what;
    }
  }
  itk::ImageRegionConstIterator<TImage> i(a, a->GetLargestPossibleRegion()), j(b, b->GetLargestPossibleRegion());
  std::size_t                           differ = 0;
  for (; !i.IsAtEnd(); ++i, ++j)
  {
    differ += i.Get() != j.Get();
  }
  EXPECT_EQ(differ, 0u) << what;
}

/** Counts the pixels of every region the resampler computes. */
struct PieceCounter
{
  template <typename TFilter>
  explicit PieceCounter(TFilter * filter)
  {
    filter->AddObserver(itk::StartEvent(), [this, filter](const itk::EventObject &) {
      const std::size_t n = filter->GetOutput()->GetRequestedRegion().GetNumberOfPixels();
      ++pieces;
      largest = std::max(largest, n);
      total += n;
    });
  }
  int         pieces = 0;
  std::size_t largest = 0, total = 0;
};
} // namespace

TEST(ResampleIntoRobotFrame, KeepsTheInputsSpacingAlongTheNearestAxes)
{
  // Robot axes a quarter turn about x from the image's: image z (2 mm) lies along robot y.
  auto                      image = TestVolume<ShortImage>();
  ShortImage::DirectionType identity;
  identity.SetIdentity();
  image->SetDirection(identity);
  cfr::RigidTransform imageFromRobot;
  imageFromRobot.R = Eigen::AngleAxisd(M_PI / 2, cfr::Vector3::UnitX()).toRotationMatrix();
  ShortImage::Pointer robot =
    itk::ResampleIntoRobotFrame<ShortImage>(image, itk::MakeRigidTransform(imageFromRobot), 0, 0, GridAxes::Robot);
  EXPECT_NEAR(robot->GetSpacing()[0], 0.6, 1e-12);
  EXPECT_NEAR(robot->GetSpacing()[1], 2.0, 1e-12);
  EXPECT_NEAR(robot->GetSpacing()[2], 0.7, 1e-12);
  // Aligned this way the footprint is the input's own box: the same number of voxels.
  EXPECT_EQ(robot->GetLargestPossibleRegion().GetNumberOfPixels(),
            image->GetLargestPossibleRegion().GetNumberOfPixels());
  EXPECT_TRUE(itk::testing::CornersOutside<ShortImage>(image, robot, imageFromRobot.Inverse()).empty());
  // The output keeps the input's pixel type (short here) and the isotropic option still works.
  ShortImage::Pointer iso =
    itk::ResampleIntoRobotFrame<ShortImage>(image, itk::MakeRigidTransform(imageFromRobot), 1.5, 0, GridAxes::Robot);
  EXPECT_EQ(iso->GetSpacing()[0], 1.5);
  EXPECT_EQ(iso->GetSpacing()[1], 1.5);
}

TEST(ResampleIntoRobotFrame, AClipBoxLimitsTheGridAndOneOutsideTheImageIsRefused)
{
  auto image = TestVolume<FloatImage>();
  using Resampler = itk::ResampleIntoRobotFrameImageFilter<FloatImage>;
  auto resampler = Resampler::New();
  resampler->SetInput(image);
  resampler->SetTransform(itk::MakeRigidTransform(SomeImageFromRobot()));
  resampler->SetGridAxes(GridAxes::Robot);
  resampler->UpdateOutputInformation();
  const auto whole = resampler->GetOutput()->GetLargestPossibleRegion();
  // A box around the centre of the footprint.
  Resampler::PointType  lower, upper, centre;
  FloatImage::IndexType middle = whole.GetIndex();
  for (unsigned d = 0; d < 3; ++d)
  {
    middle[d] += itk::IndexValueType(whole.GetSize()[d] / 2);
  }
  resampler->GetOutput()->TransformIndexToPhysicalPoint(middle, centre);
  for (unsigned d = 0; d < 3; ++d)
  {
    lower[d] = centre[d] - 4;
    upper[d] = centre[d] + 6;
  }
  resampler->SetClipBox(upper, lower); // either order
  resampler->Update();
  const FloatImage * clipped = resampler->GetOutput();
  const auto         size = clipped->GetLargestPossibleRegion().GetSize();
  for (unsigned d = 0; d < 3; ++d)
  {
    const double spacing = clipped->GetSpacing()[d];
    EXPECT_EQ(size[d], std::size_t(std::ceil(10.0 / spacing))) << d;
    EXPECT_NEAR(clipped->GetOrigin()[d], lower[d] + 0.5 * spacing, 1e-9) << d;
  }
  EXPECT_LT(clipped->GetLargestPossibleRegion().GetNumberOfPixels(), whole.GetNumberOfPixels() / 10);
  // Cleared, the grid is the footprint's again.
  resampler->ClearClipBox();
  resampler->Update();
  EXPECT_EQ(resampler->GetOutput()->GetLargestPossibleRegion(), whole);
  // A box beside the image.
  for (unsigned d = 0; d < 3; ++d)
  {
    lower[d] = 1e4;
    upper[d] = 1e4 + 10;
  }
  resampler->SetClipBox(lower, upper);
  EXPECT_THROW(resampler->Update(), itk::ExceptionObject);
}

TEST(ResampleIntoRobotFrame, NoPoseBuildsAGridLargerThanTheBoundJudgedBeforeTheRegistration)
{
  // The tool judges --outputVolume before the pose is known, by MostRobotFrameGridVoxels: the
  // grid the filter builds must never exceed it, whatever the pose, spacing or clip box.
  auto image = TestVolume<FloatImage>();
  using Resampler = itk::ResampleIntoRobotFrameImageFilter<FloatImage>;
  const double                unbounded = std::numeric_limits<double>::infinity();
  const std::array<double, 3> noClip = { unbounded, unbounded, unbounded }, clip = { 9, 40, 13 };
  double                      closest[2] = { 0, 0 }; // per grid, the largest actual / bound seen without a clip box
  for (int k = 0; k < 60; ++k)
  {
    for (const GridAxes grid : { GridAxes::Input, GridAxes::Robot })
    {
      cfr::RigidTransform imageFromRobot;
      imageFromRobot.R = itk::testing::TiltRoll(0.37 * k, 1.1 * k + 0.2, 0.53 * k);
      imageFromRobot.b = cfr::Vector3(k, -2 * k, 3);
      for (const double spacing : { 0.0, 0.45, 1.3 })
      {
        for (const bool clipped : { false, true })
        {
          auto resampler = Resampler::New();
          resampler->SetInput(image);
          resampler->SetTransform(itk::MakeRigidTransform(imageFromRobot));
          resampler->SetIsotropicSpacing(spacing);
          resampler->SetGridAxes(grid);
          if (clipped)
          {
            // A box of the clip's extents around the footprint's robot-frame centre.
            itk::ContinuousIndex<double, 3> middle;
            FloatImage::PointType           p;
            for (unsigned d = 0; d < 3; ++d)
            {
              middle[d] = 0.5 * double(image->GetLargestPossibleRegion().GetSize()[d] - 1);
            }
            image->TransformContinuousIndexToPhysicalPoint(middle, p);
            const cfr::Vector3   centre = imageFromRobot.Inverse()(cfr::Vector3(p[0], p[1], p[2]));
            Resampler::PointType lower, upper;
            for (unsigned d = 0; d < 3; ++d)
            {
              lower[d] = centre(d) - 0.4 * clip[d];
              upper[d] = centre(d) + 0.6 * clip[d];
            }
            resampler->SetClipBox(lower, upper);
          }
          resampler->UpdateOutputInformation();
          const double actual = double(resampler->GetOutput()->GetLargestPossibleRegion().GetNumberOfPixels());
          const double bound = itk::MostRobotFrameGridVoxels<FloatImage>(image, grid, spacing, clipped ? clip : noClip);
          EXPECT_LE(actual, bound) << "pose " << k << ", spacing " << spacing << (clipped ? ", clipped" : "")
                                   << ", grid " << grid;
          if (!clipped)
          {
            closest[int(grid)] = std::max(closest[int(grid)], actual / bound);
          }
        }
      }
    }
  }
  // Not a bound that refuses everything: some pose comes within a factor 4 of it (the input's
  // axes unclipped: exactly).
  EXPECT_EQ(closest[int(GridAxes::Input)], 1.0);
  EXPECT_GT(closest[int(GridAxes::Robot)], 0.25);
  // A spacing too fine for any pose: more than the filter builds.
  for (const GridAxes grid : { GridAxes::Input, GridAxes::Robot })
  {
    EXPECT_GT(itk::MostRobotFrameGridVoxels<FloatImage>(image, grid, 1e-3, noClip), Resampler::MaximumNumberOfVoxels)
      << grid;
    EXPECT_FALSE(std::isfinite(itk::MostRobotFrameGridVoxels<FloatImage>(image, grid, 1e-300, noClip))) << grid;
  }
  // The input's own voxels: exactly its size, whatever the clip box's extent beyond it.
  EXPECT_EQ(itk::MostRobotFrameGridVoxels<FloatImage>(image, GridAxes::Input, 0, noClip),
            double(image->GetLargestPossibleRegion().GetNumberOfPixels()));
}

TEST(ResampleIntoRobotFrame, TheFramesBoxHoldsEveryFiducialAndAnRoiMovesAsABox)
{
  const cfr::FiducialPattern pattern = cfr::FiducialPattern::Paper();
  cfr::RigidTransform        robotFromDevice;
  robotFromDevice.R = itk::testing::TiltRoll(0.5, 1.0, 0.2);
  robotFromDevice.b = cfr::Vector3(100, -20, 7);
  const auto [lo, hi] = itk::FrameBoxInRobot(pattern, robotFromDevice, 0.0);
  const double r = 0.5 * pattern.GetTubeDiameter();
  for (std::size_t f = 0; f < pattern.size(); ++f)
  {
    const cfr::FiducialCurve & c = pattern.Curve(f);
    for (int k = 0; k <= 1000; ++k)
    {
      const cfr::Vector3 x = robotFromDevice(c.Position(c.GetS0() + (c.GetS1() - c.GetS0()) * k / 1000.0));
      EXPECT_TRUE(((x.array() - lo.array()) >= r - 0.1).all() && ((hi.array() - x.array()) >= r - 0.1).all()) << f;
    }
  }
  // Tight: the paper's frame is a cylinder of radius 25 mm and length 75 mm.
  EXPECT_LT((hi - lo).norm(), std::sqrt(3 * 2 * 25.0 * 2 * 25.0 + 75.0 * 75.0) * 1.5);
  // A box turned 45° about z: its bounds in robot coordinates hold its corners, and touch them.
  cfr::OrientedBox roi;
  roi.center = cfr::Vector3(5, 10, 15);
  roi.radius = cfr::Vector3(5, 10, 15);
  roi.axes = Eigen::AngleAxisd(M_PI / 4, cfr::Vector3::UnitZ()).toRotationMatrix();
  const auto [roiLo, roiHi] = itk::BoxInRobot(roi, robotFromDevice);
  cfr::Vector3 cornerLo = cfr::Vector3::Constant(1e9), cornerHi = -cornerLo;
  for (int corner = 0; corner < 8; ++corner)
  {
    const cfr::Vector3 sign(corner & 1 ? 1 : -1, corner & 2 ? 1 : -1, corner & 4 ? 1 : -1);
    const cfr::Vector3 x = robotFromDevice(roi.center + roi.axes * sign.cwiseProduct(roi.radius));
    EXPECT_TRUE(((x - roiLo).array() >= -1e-9).all() && ((roiHi - x).array() >= -1e-9).all());
    cornerLo = cornerLo.cwiseMin(x);
    cornerHi = cornerHi.cwiseMax(x);
  }
  EXPECT_LT((cornerLo - roiLo).norm() + (cornerHi - roiHi).norm(), 1e-9);
}

TEST(WriteImageStreamed, WritesTheVoxelsTheResamplerComputesInMemoryInEveryCompression)
{
  // The three ways the output comes about: the input's own buffer (the exact copy), its voxels
  // copied slab by slab (a clip box cutting it), the robot's grid interpolated slab by slab.
  enum class Case
  {
    ExactCopy,
    ClippedCopy,
    Robot
  };
  for (const Case c : { Case::ExactCopy, Case::ClippedCopy, Case::Robot })
  {
    const GridAxes grid = c == Case::Robot ? GridAxes::Robot : GridAxes::Input;
    auto           image = TestVolume<ShortImage>();
    using Resampler = itk::ResampleIntoRobotFrameImageFilter<ShortImage>;
    ShortImage::Pointer whole =
      itk::ResampleIntoRobotFrame<ShortImage>(image, itk::MakeRigidTransform(SomeImageFromRobot()), 0, 0, grid);
    // The clip: 6 mm around the grid's centre, a sub-block of the input's voxels.
    Resampler::PointType centre, lower, upper;
    auto                 middle = whole->GetLargestPossibleRegion().GetUpperIndex();
    for (unsigned d = 0; d < 3; ++d)
    {
      middle[d] /= 2;
    }
    whole->TransformIndexToPhysicalPoint(middle, centre);
    for (unsigned d = 0; d < 3; ++d)
    {
      lower[d] = centre[d] - 6;
      upper[d] = centre[d] + 6;
    }
    ShortImage::Pointer inMemory = whole;
    if (c == Case::ClippedCopy)
    {
      auto clipped = Resampler::New();
      clipped->SetInput(image);
      clipped->SetTransform(itk::MakeRigidTransform(SomeImageFromRobot()));
      clipped->SetClipBox(lower, upper);
      clipped->Update();
      inMemory = clipped->GetOutput();
      ASSERT_LT(inMemory->GetLargestPossibleRegion().GetNumberOfPixels(),
                whole->GetLargestPossibleRegion().GetNumberOfPixels());
      ASSERT_GT(inMemory->GetLargestPossibleRegion().GetSize()[2], 3u); // more than one slab
    }
    const std::size_t sliceBytes = inMemory->GetLargestPossibleRegion().GetSize()[0] *
                                   inMemory->GetLargestPossibleRegion().GetSize()[1] * sizeof(short);
    for (const std::string name : { "none.nrrd", "fast.nrrd", "small.nrrd", "none.mha", "fast.nii.gz" })
    {
      const std::string            path = itk::testing::TempPath("streamed-" + name);
      const itk::VolumeCompression compression = itk::VolumeCompressionFromString(name.substr(0, name.find('.')));
      auto                         resampler = Resampler::New();
      resampler->SetInput(image);
      resampler->SetTransform(itk::MakeRigidTransform(SomeImageFromRobot()));
      resampler->SetGridAxes(grid);
      if (c == Case::ClippedCopy)
      {
        resampler->SetClipBox(lower, upper);
      }
      PieceCounter pieces(resampler.GetPointer());
      // Three slices a slab: the last slab is a partial one.
      itk::WriteImageStreamed(resampler.GetPointer(), path, compression, 3 * sliceBytes);
      const std::string what = name + (c == Case::ExactCopy     ? " (exact copy)"
                                       : c == Case::ClippedCopy ? " (clipped copy)"
                                                                : " (robot grid)");
      ExpectSameImage<ShortImage>(inMemory, ReadBack<ShortImage>(path), what);
      EXPECT_EQ(resampler->IsExactCopy(), c == Case::ExactCopy) << what;
      const std::size_t nz = inMemory->GetLargestPossibleRegion().GetSize()[2];
      if (c == Case::ExactCopy)
      {
        // Nothing computed: the output is the input's buffer, taken once for every slab.
        EXPECT_EQ(pieces.pieces, 1) << what;
        EXPECT_EQ(resampler->GetOutput()->GetBufferPointer(), image->GetBufferPointer()) << what;
      }
      else if (name.find(".nrrd") != std::string::npos)
      {
        // Streamed: pieces of three slices, each voxel computed once.
        EXPECT_EQ(pieces.pieces, int((nz + 2) / 3)) << what;
        EXPECT_LE(pieces.largest, 3 * sliceBytes / sizeof(short)) << what;
        EXPECT_EQ(pieces.total, inMemory->GetLargestPossibleRegion().GetNumberOfPixels()) << what;
      }
      else if (name == "none.mha")
      {
        // ITK's MetaImage writer streams too (its own split into about as many pieces).
        EXPECT_GT(pieces.pieces, int(nz / 4)) << what;
        EXPECT_EQ(pieces.total, inMemory->GetLargestPossibleRegion().GetNumberOfPixels()) << what;
      }
      std::ifstream in(path, std::ios::binary);
      std::string   header(2000, '\0'); // more than the header, oblique directions included
      in.read(&header[0], 2000);
      if (name == "fast.nrrd" || name == "small.nrrd")
      {
        EXPECT_NE(header.find("encoding: gzip"), std::string::npos) << what;
      }
      if (name == "none.nrrd")
      {
        EXPECT_NE(header.find("encoding: raw"), std::string::npos);
        EXPECT_NE(header.find("type: short"), std::string::npos);
        EXPECT_EQ(std::filesystem::file_size(path),
                  header.find("\n\n") + 2 + inMemory->GetLargestPossibleRegion().GetNumberOfPixels() * 2);
      }
    }
    EXPECT_LT(std::filesystem::file_size(itk::testing::TempPath("streamed-small.nrrd")),
              std::filesystem::file_size(itk::testing::TempPath("streamed-none.nrrd")));
  }
  EXPECT_THROW(itk::VolumeCompressionFromString("zip"), itk::ExceptionObject);
}

TEST(WriteImageStreamed, TheExactCopyWritesTheInputsPixelsAndLeavesTheInputAsItWas)
{
  auto                     image = TestVolume<ShortImage>();
  const std::vector<short> before(image->GetBufferPointer(),
                                  image->GetBufferPointer() + image->GetPixelContainer()->Size());
  using Resampler = itk::ResampleIntoRobotFrameImageFilter<ShortImage>;
  for (const std::string name : { "copy.nrrd", "copy.mha" })
  {
    auto resampler = Resampler::New();
    resampler->SetInput(image);
    resampler->SetTransform(itk::MakeRigidTransform(SomeImageFromRobot()));
    const std::string path = itk::testing::TempPath("streamed-" + name);
    itk::WriteImageStreamed(resampler.GetPointer(), path, itk::VolumeCompression::Fast, 1);
    ASSERT_TRUE(resampler->IsExactCopy());
    // The file holds the input's pixels in the input's order, under the robot-frame geometry.
    auto back = ReadBack<ShortImage>(path);
    ASSERT_EQ(back->GetPixelContainer()->Size(), before.size()) << name;
    EXPECT_TRUE(std::equal(before.begin(), before.end(), back->GetBufferPointer())) << name;
    EXPECT_LT((back->GetSpacing() - image->GetSpacing()).GetNorm(), 1e-9) << name; // as the text header rounds
    EXPECT_GT((back->GetOrigin() - image->GetOrigin()).GetNorm(), 1.0) << name;    // moved into robot coordinates
    // Writing changed nothing of the input, and the output is its buffer, not a second volume.
    EXPECT_TRUE(std::equal(before.begin(), before.end(), image->GetBufferPointer())) << name;
    EXPECT_EQ(resampler->GetOutput()->GetPixelContainer(), image->GetPixelContainer()) << name;
  }
  // ResampleIntoRobotFrame() returns an image of its own: changing it leaves the input alone.
  ShortImage::Pointer copy =
    itk::ResampleIntoRobotFrame<ShortImage>(image, itk::MakeRigidTransform(SomeImageFromRobot()));
  ASSERT_NE(copy->GetBufferPointer(), image->GetBufferPointer());
  EXPECT_TRUE(std::equal(before.begin(), before.end(), copy->GetBufferPointer()));
  copy->FillBuffer(-7);
  EXPECT_TRUE(std::equal(before.begin(), before.end(), image->GetBufferPointer()));
}

TEST(WriteImageStreamed, FloatImagesToo)
{
  auto                image = TestVolume<FloatImage>();
  FloatImage::Pointer inMemory =
    itk::ResampleIntoRobotFrame<FloatImage>(image, itk::MakeRigidTransform(SomeImageFromRobot()));
  auto resampler = itk::ResampleIntoRobotFrameImageFilter<FloatImage>::New();
  resampler->SetInput(image);
  resampler->SetTransform(itk::MakeRigidTransform(SomeImageFromRobot()));
  const std::string path = itk::testing::TempPath("streamed-float.nrrd");
  itk::WriteImageStreamed(resampler.GetPointer(), path, itk::VolumeCompression::Fast, 1); // a slice a slab
  ExpectSameImage<FloatImage>(inMemory, ReadBack<FloatImage>(path), "float");
}

TEST(WriteImageStreamed, AFailedWriteLeavesNoFile)
{
  auto image = TestVolume<ShortImage>();
  auto resampler = itk::ResampleIntoRobotFrameImageFilter<ShortImage>::New();
  resampler->SetInput(image);
  resampler->SetTransform(itk::MakeRigidTransform(SomeImageFromRobot()));
  const std::string missing = itk::testing::TempPath("no-such-directory") + "/volume.nrrd";
  EXPECT_THROW(itk::WriteImageStreamed(resampler.GetPointer(), missing, itk::VolumeCompression::None),
               itk::ExceptionObject);
  EXPECT_FALSE(std::filesystem::exists(std::filesystem::path(missing).parent_path()));
  // The upstream cannot run (a clip box beside the image): nothing written, no temporary left.
  const std::string path = itk::testing::TempPath("streamed-failed.nrrd");
  std::filesystem::remove(path);
  auto broken = itk::ResampleIntoRobotFrameImageFilter<ShortImage>::New();
  broken->SetInput(image);
  broken->SetTransform(itk::MakeRigidTransform(SomeImageFromRobot()));
  broken->SetClipBox(itk::Point<double, 3>(1e4), itk::Point<double, 3>(2e4));
  EXPECT_THROW(itk::WriteImageStreamed(broken.GetPointer(), path, itk::VolumeCompression::Fast), itk::ExceptionObject);
  EXPECT_FALSE(std::filesystem::exists(path));
  for (const auto & entry : std::filesystem::directory_iterator(std::filesystem::path(path).parent_path()))
  {
    EXPECT_EQ(entry.path().filename().string().find("streamed-failed"), std::string::npos) << entry.path();
  }
}

namespace
{
/** ITK's linear interpolator under another name: the robot-frame resampler then leaves the
 * work to ResampleImageFilter's own loop, the reference for its inlined one. */
template <typename TImage>
class ReferenceLinearInterpolator : public itk::LinearInterpolateImageFunction<TImage, double>
{
public:
  using Self = ReferenceLinearInterpolator;
  using Pointer = itk::SmartPointer<Self>;
  itkNewMacro(Self);
};

template <typename TImage>
void
ExpectTheInlinedLoopIsResampleImageFiltersOwn(const cfr::RigidTransform & imageFromRobot, const std::string & what)
{
  auto image = TestVolume<TImage>();
  auto fast = itk::ResampleIntoRobotFrameImageFilter<TImage>::New();
  auto reference = itk::ResampleIntoRobotFrameImageFilter<TImage>::New();
  for (auto * r : { fast.GetPointer(), reference.GetPointer() })
  {
    r->SetInput(image);
    r->SetTransform(itk::MakeRigidTransform(imageFromRobot));
    r->SetGridAxes(GridAxes::Robot);
    r->SetIsotropicSpacing(0.37); // finer than the input: many pixels between voxels and at the borders
    r->SetDefaultPixelValue(-7);
  }
  reference->SetInterpolator(ReferenceLinearInterpolator<TImage>::New());
  fast->Update();
  reference->Update();
  ExpectSameImage<TImage>(fast->GetOutput(), reference->GetOutput(), what);
  // The loop runs in tiles of 8 × 4 lines, 64 pixels at a time: thread regions that cut
  // across tiles (7 and 64 work units) give the same pixels.
  const auto outputSize = fast->GetOutput()->GetLargestPossibleRegion().GetSize();
  EXPECT_NE(outputSize[1] % 8, 0u) << what << ": a partial tile in y";
  for (unsigned units : { 7u, 64u })
  {
    auto split = itk::ResampleIntoRobotFrameImageFilter<TImage>::New();
    split->SetInput(image);
    split->SetTransform(itk::MakeRigidTransform(imageFromRobot));
    split->SetGridAxes(GridAxes::Robot);
    split->SetIsotropicSpacing(0.37);
    split->SetDefaultPixelValue(-7);
    split->GetMultiThreader()->SetNumberOfWorkUnits(units);
    split->Update();
    ExpectSameImage<TImage>(
      split->GetOutput(), reference->GetOutput(), what + ", " + std::to_string(units) + " work units");
  }
  std::size_t inside = 0;
  for (itk::ImageRegionConstIterator<TImage> i(fast->GetOutput(), fast->GetOutput()->GetLargestPossibleRegion());
       !i.IsAtEnd();
       ++i)
  {
    inside += i.Get() != -7;
  }
  EXPECT_GT(inside, fast->GetOutput()->GetLargestPossibleRegion().GetNumberOfPixels() / 10) << what;
}
} // namespace

TEST(ResampleIntoRobotFrame, ItsLoopGivesResampleImageFiltersValuesBitForBit)
{
  ExpectTheInlinedLoopIsResampleImageFiltersOwn<FloatImage>(SomeImageFromRobot(), "float, oblique");
  ExpectTheInlinedLoopIsResampleImageFiltersOwn<ShortImage>(SomeImageFromRobot(), "short, oblique");
  // Axis-aligned: rows parallel to the input's, so the inside test is constant along them.
  cfr::RigidTransform aligned;
  aligned.R = itk::testing::TiltRoll(0.2, 0.4, 1.0); // the test volume's own direction
  aligned.b = cfr::Vector3(0.3, -0.2, 0.1);
  ExpectTheInlinedLoopIsResampleImageFiltersOwn<FloatImage>(aligned, "float, aligned");
  ExpectTheInlinedLoopIsResampleImageFiltersOwn<ShortImage>(aligned, "short, aligned");
}
