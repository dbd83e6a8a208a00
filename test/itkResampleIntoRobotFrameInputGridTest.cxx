/*=========================================================================
 *  CurveFiducialRegistration — the robot-frame filter's default grid, the input's own voxels
 *  placed in robot coordinates: copied bit for bit, each voxel where image_from_robot puts it
 *  back on the input's; a clip box keeps a sub-block; a transform that is not rigid is refused;
 *  written as NRRD it reads back oblique.
 *=========================================================================*/
#include "itkCurveFiducialTestUtilities.h"

#include "itkAffineTransform.h"
#include "itkBSplineTransform.h"
#include "itkCurveFiducialTransformFile.h"
#include "itkImageFileReader.h"
#include "itkLinearInterpolateImageFunction.h"
#include "itkResampleIntoRobotFrameImageFilter.h"
#include "itkStreamedImageFileWriter.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>

namespace
{
using ShortImage = itk::Image<short, 3>;
using FloatImage = itk::Image<float, 3>;
using GridAxes = itk::ResampleIntoRobotFrameImageFilterEnums::GridAxes;

/** An image of distinct values, `size` voxels of 0.6 × 0.7 × 2 mm, direction R · diag(flip). */
template <typename TImage>
typename TImage::Pointer
Volume(typename TImage::SizeType size, const cfr::Matrix3 & R, double flip = 1)
{
  auto image = TImage::New();
  image->SetRegions(typename TImage::RegionType(size));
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
  for (unsigned i = 0; i < 3; ++i)
  {
    for (unsigned j = 0; j < 3; ++j)
    {
      direction[i][j] = R(i, j) * (j == 1 ? flip : 1.0);
    }
  }
  image->SetDirection(direction);
  std::size_t k = 0;
  for (auto * p = image->GetBufferPointer();
       p != image->GetBufferPointer() + image->GetLargestPossibleRegion().GetNumberOfPixels();
       ++p, ++k)
  {
    *p = static_cast<typename TImage::PixelType>(int(k * 7919 % 4001) - 1000);
  }
  return image;
}

ShortImage::SizeType
Size(unsigned x, unsigned y, unsigned z)
{
  return { { x, y, z } };
}

cfr::RigidTransform
SomeImageFromRobot()
{
  cfr::RigidTransform t;
  t.R = itk::testing::TiltRoll(0.3, 2.0, 0.7);
  t.b = cfr::Vector3(3, -8, 40);
  return t;
}

cfr::Vector3
ToVector(const itk::Point<double, 3> & p)
{
  return cfr::Vector3(p[0], p[1], p[2]);
}

/** The output of the Input grid at the input's spacing is the input: its size, spacing, pixel
 * values bit for bit; each voxel, taken back through image_from_robot, on the input's voxel. */
void
ExpectTheInputsVoxels(const ShortImage * image, const cfr::RigidTransform & imageFromRobot, const std::string & what,
                      unsigned workUnits = 0)
{
  auto resampler = itk::ResampleIntoRobotFrameImageFilter<ShortImage>::New();
  resampler->SetInput(image);
  resampler->SetTransform(itk::MakeRigidTransform(imageFromRobot));
  resampler->SetDefaultPixelValue(-7);
  if (workUnits)
  {
    resampler->GetMultiThreader()->SetNumberOfWorkUnits(workUnits);
  }
  resampler->Update();
  const ShortImage * out = resampler->GetOutput();
  const auto         region = image->GetLargestPossibleRegion();
  ASSERT_EQ(out->GetLargestPossibleRegion().GetSize(), region.GetSize()) << what;
  EXPECT_EQ(out->GetSpacing(), image->GetSpacing()) << what;
  EXPECT_EQ(0,
            std::memcmp(out->GetBufferPointer(), image->GetBufferPointer(), region.GetNumberOfPixels() * sizeof(short)))
    << what;
  // Orthonormal, of the input's handedness.
  const auto & D = out->GetDirection().GetVnlMatrix();
  const auto   I = (D.transpose() * D - vnl_matrix_fixed<double, 3, 3>().set_identity()).absolute_value_max();
  EXPECT_LT(I, 1e-12) << what;
  EXPECT_NEAR(vnl_determinant(D), vnl_determinant(image->GetDirection().GetVnlMatrix()), 1e-12) << what;
  const auto size = region.GetSize();
  for (int k = 0; k < 20; ++k)
  {
    // The corners, then voxels spread through the volume.
    ShortImage::IndexType index;
    for (unsigned d = 0; d < 3; ++d)
    {
      index[d] = k < 8 ? ((k >> d) & 1 ? itk::IndexValueType(size[d]) - 1 : 0)
                       : itk::IndexValueType((k * (d + 3) * 7) % size[d]);
    }
    ShortImage::PointType inRobot, inImage;
    out->TransformIndexToPhysicalPoint(index, inRobot);
    image->TransformIndexToPhysicalPoint(index, inImage);
    EXPECT_LT((imageFromRobot(ToVector(inRobot)) - ToVector(inImage)).norm(), 1e-6) << what << ", voxel " << index;
    EXPECT_EQ(out->GetPixel(index), image->GetPixel(index)) << what;
  }
}
} // namespace

TEST(ResampleIntoRobotFrameInputGrid, IsTheInputsVoxelsInRobotCoordinates)
{
  const cfr::Matrix3 oblique = itk::testing::TiltRoll(0.2, 0.4, 1.0);
  ExpectTheInputsVoxels(Volume<ShortImage>(Size(40, 30, 12), oblique), SomeImageFromRobot(), "oblique");
  ExpectTheInputsVoxels(
    Volume<ShortImage>(Size(40, 30, 12), oblique), SomeImageFromRobot(), "oblique, 7 work units", 7);
  // A quarter turn: the grid's axes exactly permuted robot axes.
  cfr::RigidTransform quarter;
  quarter.R = Eigen::AngleAxisd(M_PI / 2, cfr::Vector3::UnitX()).toRotationMatrix();
  quarter.b = cfr::Vector3(1, 2, 3);
  ExpectTheInputsVoxels(Volume<ShortImage>(Size(40, 30, 12), cfr::Matrix3::Identity()), quarter, "90 degrees");
  // A left-handed input direction (det −1, a flipped y axis): the grid stays left-handed.
  ExpectTheInputsVoxels(Volume<ShortImage>(Size(40, 30, 12), oblique, -1), SomeImageFromRobot(), "flipped");
  // A tiny volume, one voxel across.
  ExpectTheInputsVoxels(Volume<ShortImage>(Size(1, 1, 9), oblique), SomeImageFromRobot(), "1 x 1 x 9");
  ExpectTheInputsVoxels(Volume<ShortImage>(Size(1, 1, 1), oblique), SomeImageFromRobot(), "1 x 1 x 1");
}

TEST(ResampleIntoRobotFrameInputGrid, IsTheDefaultAndItsSettingMarksTheFilterModified)
{
  auto resampler = itk::ResampleIntoRobotFrameImageFilter<ShortImage>::New();
  EXPECT_EQ(resampler->GetGridAxes(), GridAxes::Input);
  const auto before = static_cast<const itk::Object *>(resampler.GetPointer())->GetMTime();
  resampler->SetGridAxes(GridAxes::Input);
  EXPECT_EQ(static_cast<const itk::Object *>(resampler.GetPointer())->GetMTime(), before);
  resampler->SetGridAxes(GridAxes::Robot);
  EXPECT_GT(static_cast<const itk::Object *>(resampler.GetPointer())->GetMTime(), before);
  std::ostringstream printed;
  resampler->Print(printed);
  EXPECT_NE(printed.str().find("GridAxes: Robot"), std::string::npos) << printed.str();
}

TEST(ResampleIntoRobotFrameInputGrid, AClipBoxKeepsTheSubBlockOfVoxelsCoveringIt)
{
  auto                      image = Volume<ShortImage>(Size(40, 30, 12), itk::testing::TiltRoll(0.2, 0.4, 1.0));
  const cfr::RigidTransform imageFromRobot = SomeImageFromRobot();
  using Resampler = itk::ResampleIntoRobotFrameImageFilter<ShortImage>;
  // A box around the robot-frame point of the input's voxel (20, 15, 6), partly outside the
  // image along z (12 slices of 2 mm).
  ShortImage::PointType centre;
  image->TransformIndexToPhysicalPoint({ { 20, 15, 6 } }, centre);
  const cfr::Vector3   c = imageFromRobot.Inverse()(ToVector(centre));
  Resampler::PointType lower, upper;
  for (unsigned d = 0; d < 3; ++d)
  {
    lower[d] = c(d) - 5;
    upper[d] = c(d) + 7;
  }
  auto resampler = Resampler::New();
  resampler->SetInput(image);
  resampler->SetTransform(itk::MakeRigidTransform(imageFromRobot));
  resampler->SetClipBox(lower, upper);
  resampler->Update();
  const ShortImage * out = resampler->GetOutput();
  const auto         size = out->GetLargestPossibleRegion().GetSize();
  EXPECT_LT(out->GetLargestPossibleRegion().GetNumberOfPixels(),
            image->GetLargestPossibleRegion().GetNumberOfPixels() / 3);
  // The block's first voxel is an input voxel: its index there, an integer.
  itk::ContinuousIndex<double, 3> first;
  ShortImage::PointType           p;
  for (unsigned d = 0; d < 3; ++d)
  {
    p[d] = imageFromRobot(ToVector(out->GetOrigin()))(d);
  }
  image->TransformPhysicalPointToContinuousIndex(p, first);
  ShortImage::IndexType start;
  for (unsigned d = 0; d < 3; ++d)
  {
    start[d] = itk::Math::Round<itk::IndexValueType>(first[d]);
    EXPECT_NEAR(first[d], double(start[d]), 1e-6) << d;
    EXPECT_GE(start[d], 0);
    EXPECT_LE(start[d] + itk::IndexValueType(size[d]),
              itk::IndexValueType(image->GetLargestPossibleRegion().GetSize()[d]));
  }
  EXPECT_EQ(out->GetSpacing(), image->GetSpacing());
  EXPECT_EQ(out->GetDirection(), resampler->GetOutputDirection());
  // Its values are the input's, bit for bit.
  const ShortImage::RegionType block(start, size);
  std::size_t                  differ = 0, inside = 0, missed = 0;
  for (itk::ImageRegionConstIteratorWithIndex<ShortImage> i(out, out->GetLargestPossibleRegion()); !i.IsAtEnd(); ++i)
  {
    differ += i.Get() != image->GetPixel(start + (i.GetIndex() - ShortImage::IndexType()));
  }
  EXPECT_EQ(differ, 0u);
  // Every input voxel whose centre lies in the box is in the block.
  for (itk::ImageRegionConstIteratorWithIndex<ShortImage> i(image, image->GetLargestPossibleRegion()); !i.IsAtEnd();
       ++i)
  {
    image->TransformIndexToPhysicalPoint(i.GetIndex(), p);
    const cfr::Vector3 q = imageFromRobot.Inverse()(ToVector(p));
    if ((q.array() >= ToVector(lower).array()).all() && (q.array() <= ToVector(upper).array()).all())
    {
      ++inside;
      missed += !block.IsInside(i.GetIndex());
    }
  }
  EXPECT_GT(inside, 100u);
  EXPECT_EQ(missed, 0u);
  // A box beside the image: refused.
  resampler->SetClipBox(itk::Point<double, 3>(1e4), itk::Point<double, 3>(1e4 + 10));
  try
  {
    resampler->Update();
    FAIL() << "a clip box beside the image gave a grid";
  }
  catch (const itk::ExceptionObject & e)
  {
    EXPECT_NE(std::string(e.GetDescription()).find("does not overlap the image"), std::string::npos)
      << e.GetDescription();
  }
}

TEST(ResampleIntoRobotFrameInputGrid, AnIsotropicSpacingKeepsTheInputsAxesAndInterpolates)
{
  auto                      image = Volume<FloatImage>(Size(40, 30, 12), itk::testing::TiltRoll(0.2, 0.4, 1.0));
  const cfr::RigidTransform imageFromRobot = SomeImageFromRobot();
  FloatImage::Pointer copy = itk::ResampleIntoRobotFrame<FloatImage>(image, itk::MakeRigidTransform(imageFromRobot));
  FloatImage::Pointer iso =
    itk::ResampleIntoRobotFrame<FloatImage>(image, itk::MakeRigidTransform(imageFromRobot), 0.5, -7);
  EXPECT_EQ(iso->GetDirection(), copy->GetDirection());
  // The footprint at 0.5 mm: 24 / 0.5, 21 / 0.5, 24 / 0.5 voxels.
  EXPECT_EQ(iso->GetLargestPossibleRegion().GetSize(), Size(48, 42, 48));
  auto interpolator = itk::LinearInterpolateImageFunction<FloatImage, double>::New();
  interpolator->SetInputImage(image);
  int checked = 0;
  for (int k = 0; k < 50; ++k)
  {
    const FloatImage::IndexType index = { { (k * 7) % 48, (k * 11) % 42, (k * 5) % 48 } };
    FloatImage::PointType       q, p;
    iso->TransformIndexToPhysicalPoint(index, q);
    for (unsigned d = 0; d < 3; ++d)
    {
      p[d] = imageFromRobot(ToVector(q))(d);
    }
    // Every voxel centre lies inside the input's footprint: each has a value.
    itk::ContinuousIndex<double, 3> ci;
    image->TransformPhysicalPointToContinuousIndex(p, ci);
    if (interpolator->IsInsideBuffer(ci))
    {
      EXPECT_NEAR(iso->GetPixel(index), interpolator->EvaluateAtContinuousIndex(ci), 1e-3) << index;
      ++checked;
    }
    else
    {
      EXPECT_EQ(iso->GetPixel(index), -7.0f) << index; // the outer half voxel of the footprint
    }
  }
  EXPECT_GT(checked, 30);
}

TEST(ResampleIntoRobotFrameInputGrid, ATransformThatIsNotRigidIsRefusedWithTheRobotGridNamed)
{
  auto image = Volume<ShortImage>(Size(20, 20, 6), itk::testing::TiltRoll(0.2, 0.4, 1.0));
  using Resampler = itk::ResampleIntoRobotFrameImageFilter<ShortImage>;
  const auto refusal = [&](const itk::Transform<double, 3, 3> * transform) -> std::string {
    auto resampler = Resampler::New();
    resampler->SetInput(image);
    resampler->SetTransform(transform);
    try
    {
      resampler->Update();
    }
    catch (const itk::ExceptionObject & e)
    {
      return e.GetDescription();
    }
    return {};
  };
  // A scaling: linear, not rigid.
  auto scaled = itk::AffineTransform<double, 3>::New();
  scaled->Scale(1.1);
  const std::string scaling = refusal(scaled);
  EXPECT_NE(scaling.find("rigid"), std::string::npos) << scaling;
  EXPECT_NE(scaling.find("GridAxes Robot"), std::string::npos) << scaling;
  // Not linear: a B-spline.
  auto              bspline = itk::BSplineTransform<double, 3, 3>::New();
  const std::string bent = refusal(bspline);
  EXPECT_NE(bent.find("not linear"), std::string::npos) << bent;
  EXPECT_NE(bent.find("GridAxes Robot"), std::string::npos) << bent;
  // The robot's grid takes the scaling (it interpolates).
  auto robot = Resampler::New();
  robot->SetInput(image);
  robot->SetTransform(scaled);
  robot->SetGridAxes(GridAxes::Robot);
  EXPECT_NO_THROW(robot->Update());
  // A rigid transform: no refusal.
  EXPECT_EQ(refusal(itk::MakeRigidTransform(SomeImageFromRobot())), "");
}

TEST(ResampleIntoRobotFrameInputGrid, WrittenAsNrrdItReadsBackObliqueWithTheInputsVoxels)
{
  auto image = Volume<ShortImage>(Size(40, 30, 12), itk::testing::TiltRoll(0.2, 0.4, 1.0));
  auto resampler = itk::ResampleIntoRobotFrameImageFilter<ShortImage>::New();
  resampler->SetInput(image);
  resampler->SetTransform(itk::MakeRigidTransform(SomeImageFromRobot()));
  const std::string path = itk::testing::TempPath("input-grid.nrrd");
  // Two slices a slab: the copy runs slab by slab.
  itk::WriteImageStreamed(resampler.GetPointer(), path, itk::VolumeCompression::None, 2 * 40 * 30 * sizeof(short));
  auto reader = itk::ImageFileReader<ShortImage>::New();
  reader->SetFileName(path);
  reader->Update();
  const ShortImage * back = reader->GetOutput();
  ASSERT_EQ(back->GetLargestPossibleRegion().GetSize(), image->GetLargestPossibleRegion().GetSize());
  EXPECT_EQ(0, std::memcmp(back->GetBufferPointer(), image->GetBufferPointer(), 40 * 30 * 12 * sizeof(short)));
  double offDiagonal = 0;
  for (unsigned i = 0; i < 3; ++i)
  {
    EXPECT_NEAR(back->GetOrigin()[i], resampler->GetOutput()->GetOrigin()[i], 1e-9);
    EXPECT_NEAR(back->GetSpacing()[i], image->GetSpacing()[i], 1e-12);
    for (unsigned j = 0; j < 3; ++j)
    {
      EXPECT_NEAR(back->GetDirection()[i][j], resampler->GetOutput()->GetDirection()[i][j], 1e-9);
      offDiagonal = std::max(offDiagonal, i == j ? 0.0 : std::abs(back->GetDirection()[i][j]));
    }
  }
  EXPECT_GT(offDiagonal, 0.1); // oblique
  std::ifstream in(path, std::ios::binary);
  std::string   header(400, '\0');
  in.read(&header[0], 400);
  // The file's own first axis: the input's first voxel step (0.6 mm) turned off every robot axis.
  const auto at = header.find("space directions: ");
  ASSERT_NE(at, std::string::npos) << header;
  double v[3] = { 0, 0, 0 };
  ASSERT_EQ(std::sscanf(header.c_str() + at, "space directions: (%lf,%lf,%lf)", v, v + 1, v + 2), 3) << header;
  EXPECT_NEAR(std::hypot(v[0], v[1], v[2]), 0.6, 1e-9);
  EXPECT_GT(std::min({ std::abs(v[0]), std::abs(v[1]), std::abs(v[2]) }), 0.01) << header;
}
