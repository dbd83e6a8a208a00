/*=========================================================================
 *  Tests of the oriented box (3D Slicer's ROI, rotated or not).
 *=========================================================================*/
#include "cfrOrientedBox.h"
#include "cfrTestUtilities.h"

#include <gtest/gtest.h>

#include <random>
#include <sstream>

namespace cfr
{
namespace
{
// The 15 numbers as vtkMRMLMarkupsROINode::WriteCLI prints them: centre, half-widths, then
// for each row r of the axes matrix (columns = axes) the values axis0[r], axis1[r], axis2[r].
std::vector<double>
SlicerNumbers(const Vector3 & center, const Vector3 & radius, const Matrix3 & axes)
{
  std::vector<double> v = { center.x(), center.y(), center.z(), radius.x(), radius.y(), radius.z() };
  for (int row = 0; row < 3; ++row)
  {
    for (int axis = 0; axis < 3; ++axis)
    {
      v.push_back(axes.col(axis)(row));
    }
  }
  return v;
}

TEST(OrientedBox, SixNumbersAreAnAxisAlignedBox)
{
  const OrientedBox box = OrientedBoxFromNumbers({ 1, 2, 3, 10, 20, 30 });
  EXPECT_TRUE(box.IsAxisAligned());
  EXPECT_TRUE(box.Contains(Vector3(11, 2, 3)));
  EXPECT_FALSE(box.Contains(Vector3(11.001, 2, 3)));
  EXPECT_TRUE(box.Contains(Vector3(1, -18, 33)));
  EXPECT_FALSE(box.Contains(Vector3(1, 2, 33.01)));
}

TEST(OrientedBox, TwoCornersInAnyOrder)
{
  const OrientedBox box = OrientedBox::FromCorners(Vector3(10, -2, 5), Vector3(-10, 2, 1));
  EXPECT_EQ(box.center, Vector3(0, 0, 3));
  EXPECT_EQ(box.radius, Vector3(10, 2, 2));
  EXPECT_TRUE(box.IsAxisAligned());
  EXPECT_TRUE(box.Contains(Vector3(-10, 2, 1)));
  EXPECT_FALSE(box.Contains(Vector3(0, 0, 5.01)));
}

TEST(OrientedBox, FifteenNumbersInSlicersLayoutGiveTheAxes)
{
  std::mt19937_64 rng(3);
  for (int trial = 0; trial < 50; ++trial)
  {
    const Matrix3     axes = testing::RandomRotation(rng);
    const Vector3     center(5, -7, 12), radius(30, 10, 4);
    const OrientedBox box = OrientedBoxFromNumbers(SlicerNumbers(center, radius, axes));
    EXPECT_LT((box.axes - axes).norm(), 1e-12);
    // Just inside and just outside along each of the box's own axes, from the centre.
    for (int k = 0; k < 3; ++k)
    {
      EXPECT_TRUE(box.Contains(center + 0.999 * radius(k) * axes.col(k)));
      EXPECT_TRUE(box.Contains(center - 0.999 * radius(k) * axes.col(k)));
      EXPECT_FALSE(box.Contains(center + 1.001 * radius(k) * axes.col(k)));
    }
    // The bounds hold every corner and touch the extreme ones.
    Vector3 lower, upper;
    box.Bounds(lower, upper);
    Vector3 reachedLower = center, reachedUpper = center;
    for (int corner = 0; corner < 8; ++corner)
    {
      Vector3       local((corner & 1) ? 1 : -1, (corner & 2) ? 1 : -1, (corner & 4) ? 1 : -1);
      const Vector3 p = center + axes * local.cwiseProduct(radius);
      EXPECT_TRUE((p.array() >= lower.array() - 1e-9).all() && (p.array() <= upper.array() + 1e-9).all());
      reachedLower = reachedLower.cwiseMin(p);
      reachedUpper = reachedUpper.cwiseMax(p);
    }
    EXPECT_LT((reachedLower - lower).norm(), 1e-9);
    EXPECT_LT((reachedUpper - upper).norm(), 1e-9);
  }
}

TEST(OrientedBox, ARotatedBoxIsNotItsAxisAlignedBounds)
{
  // A long thin box along the diagonal of the x-y plane: the corner of its bounds is outside.
  const Matrix3     axes = testing::RotationZ(3.14159265358979323846 / 4);
  const OrientedBox box = OrientedBoxFromNumbers(SlicerNumbers(Vector3::Zero(), Vector3(50, 2, 2), axes));
  EXPECT_FALSE(box.IsAxisAligned());
  EXPECT_TRUE(box.Contains(Vector3(30, 30, 0)));
  EXPECT_FALSE(box.Contains(Vector3(30, -30, 0)));
  Vector3 lower, upper;
  box.Bounds(lower, upper);
  EXPECT_FALSE(box.Contains(Vector3(upper.x() - 1, lower.y() + 1, 0)));
}

TEST(OrientedBox, SixSignificantDigitsAreEnough)
{
  // Slicer prints each number with six significant digits: the axes are then orthonormal to
  // about 1e-6, and the box makes them exact.
  std::mt19937_64     rng(11);
  const Matrix3       axes = testing::RandomRotation(rng);
  std::vector<double> v = SlicerNumbers(Vector3(1, 2, 3), Vector3(4, 5, 6), axes);
  for (double & x : v)
  {
    std::ostringstream printed; // as std::stringstream << double prints in WriteCLI
    printed << x;
    x = std::stod(printed.str());
  }
  const OrientedBox box = OrientedBoxFromNumbers(v);
  EXPECT_LT((box.axes.transpose() * box.axes - Matrix3::Identity()).norm(), 1e-14);
  EXPECT_LT((box.axes - axes).norm(), 1e-5);
}

TEST(OrientedBox, RefusesWhatIsNotABox)
{
  EXPECT_THROW(OrientedBoxFromNumbers({ 1, 2, 3 }), std::invalid_argument);
  EXPECT_THROW(OrientedBoxFromNumbers({ 1, 2, 3, 4, 5, 6, 7 }), std::invalid_argument);
  EXPECT_THROW(OrientedBoxFromNumbers(std::vector<double>(16, 1.0)), std::invalid_argument);
  EXPECT_THROW(OrientedBoxFromNumbers({ 0, 0, 0, 1, 0, 1 }), std::invalid_argument);
  EXPECT_THROW(OrientedBoxFromNumbers({ 0, 0, 0, 1, -1, 1 }), std::invalid_argument);
  EXPECT_THROW(OrientedBoxFromNumbers({ 0, 0, 0, 1, 1, std::nan("") }), std::invalid_argument);
  // Axes that are not orthonormal: scaled, sheared, all zero.
  EXPECT_THROW(OrientedBoxFromNumbers(SlicerNumbers(Vector3::Zero(), Vector3::Ones(), 2 * Matrix3::Identity())),
               std::invalid_argument);
  Matrix3 shear = Matrix3::Identity();
  shear(0, 1) = 0.1;
  EXPECT_THROW(OrientedBoxFromNumbers(SlicerNumbers(Vector3::Zero(), Vector3::Ones(), shear)), std::invalid_argument);
  EXPECT_THROW(OrientedBoxFromNumbers(SlicerNumbers(Vector3::Zero(), Vector3::Ones(), Matrix3::Zero())),
               std::invalid_argument);
}

TEST(OrientedBox, AMirroredFrameOfAxesIsTheSameBox)
{
  Matrix3 mirrored = testing::RotationZ(0.3);
  mirrored.col(2) *= -1;
  const OrientedBox box = OrientedBoxFromNumbers(SlicerNumbers(Vector3::Zero(), Vector3(5, 3, 1), mirrored));
  EXPECT_LT((box.axes - mirrored).norm(), 1e-12);
  EXPECT_TRUE(box.Contains(Vector3(0, 0, 0.9)));
  EXPECT_FALSE(box.Contains(Vector3(0, 0, 1.1)));
}

} // namespace
} // namespace cfr
