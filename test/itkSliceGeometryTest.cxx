/*=========================================================================
 *  CurveFiducialRegistration — tests of each slice's own plane: attached to an image, and
 *  candidates moved from the grid's plane onto it.
 *=========================================================================*/
#include "itkSliceGeometry.h"

#include "itkCurveFiducialImageFile.h"
#include "itkSlicePlane.h"

#include <gtest/gtest.h>

namespace
{
itk::CurveFiducialImageType::Pointer
Grid(unsigned slices)
{
  auto                                   image = itk::CurveFiducialImageType::New();
  itk::CurveFiducialImageType::SizeType  size = { { 8, 8, slices } };
  itk::CurveFiducialImageType::IndexType start = { { 0, 0, 0 } };
  image->SetRegions(itk::CurveFiducialImageType::RegionType(start, size));
  itk::CurveFiducialImageType::SpacingType spacing;
  spacing[0] = 0.5;
  spacing[1] = 0.5;
  spacing[2] = 2.0;
  image->SetSpacing(spacing);
  return image;
}
} // namespace

TEST(SliceGeometry, PlanesTravelWithTheImageWhenTheyFitIt)
{
  auto                         image = Grid(3);
  std::vector<cfr::ImagePlane> planes(3);
  planes[2].origin = cfr::Vector3(1, 2, 7);
  itk::AttachSlicePlanes(image, planes);
  const std::vector<cfr::ImagePlane> back = itk::AttachedSlicePlanes(image);
  ASSERT_EQ(back.size(), 3u);
  EXPECT_EQ(back[2].origin, cfr::Vector3(1, 2, 7));
  itk::AttachSlicePlanes(image, std::vector<cfr::ImagePlane>(2));
  EXPECT_TRUE(itk::AttachedSlicePlanes(image).empty()) << "two planes for three slices are no slice geometry";
  EXPECT_TRUE(itk::AttachedSlicePlanes(Grid(3)).empty());
}

TEST(SliceGeometry, CandidatesKeepTheirInPlaneCoordinatesOnTheirOwnPlane)
{
  auto                                      image = Grid(3);
  auto                                      set = itk::FiducialCandidateSet::New();
  itk::FiducialCandidateSet::SliceContainer slices;
  std::vector<cfr::ImagePlane>              own;
  for (int k = 0; k < 3; ++k)
  {
    itk::FiducialCandidateSlice s;
    s.sliceIndex = k;
    s.plane = itk::SlicePlane(image.GetPointer(), k); // at z = 2k on the grid
    itk::FiducialCandidate c;
    c.position = s.plane.FromPlane(cfr::Vector2(1.5, -0.5));
    s.candidates.push_back(c);
    slices.push_back(s);
    // The slice's own plane: a gap after slice 0, and the stack sheared 0.3 mm per slice along x.
    cfr::ImagePlane p = s.plane;
    p.origin = cfr::Vector3(0.3 * k, 0, k == 0 ? 0.0 : 2.0 * k + 2.5);
    own.push_back(p);
  }
  set->SetSlices(slices);
  itk::PlaceCandidatesOnSlicePlanes(*set, own);
  for (int k = 0; k < 3; ++k)
  {
    const itk::FiducialCandidateSlice & s = set->GetSlices()[k];
    EXPECT_EQ(s.plane.origin, own[k].origin);
    EXPECT_LT((s.candidates[0].position - own[k].FromPlane(cfr::Vector2(1.5, -0.5))).norm(), 1e-12);
  }
  EXPECT_THROW(itk::PlaceCandidatesOnSlicePlanes(*set, std::vector<cfr::ImagePlane>(2)), itk::ExceptionObject);
  const cfr::Vector3 before = set->GetSlices()[1].candidates[0].position;
  itk::PlaceCandidatesOnSlicePlanes(*set, {});
  EXPECT_EQ(set->GetSlices()[1].candidates[0].position, before) << "no planes: nothing moves";
}
