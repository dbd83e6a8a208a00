/*=========================================================================
 *  CurveFiducialRegistration — tests of the points file.
 *=========================================================================*/
#include "cfrFileUtilities.h"
#include "cfrPointsFile.h"
#include "cfrPoseSolver.h"
#include "cfrTestUtilities.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>

using namespace cfr;

namespace
{
RigidTransform
SomePose()
{
  RigidTransform deviceFromImage;
  deviceFromImage.R = RotationFromVector({ 0.1, -0.2, 0.7 });
  deviceFromImage.b = { 3, -4, 30 };
  return deviceFromImage;
}

std::vector<SliceObservation>
SomeSlices(const FiducialPattern & pattern, bool labelled)
{
  std::vector<SliceObservation> slices;
  for (double z : { -12.0, 0.0, 9.0 })
  {
    ImagePlane plane = ImagePlane::FromNormal({ 0, 0, z }, { 0.05, 0.1, 1 });
    slices.push_back(cfr::testing::SimulateSlice(pattern, SomePose(), plane, labelled));
  }
  return slices;
}
} // namespace

TEST(PointsFile, RoundTripKeepsPointsLabelsAndPlanes)
{
  const FiducialPattern               pattern = FiducialPattern::Paper();
  const std::vector<SliceObservation> slices = SomeSlices(pattern, true);
  const PointsFile                    read = ParsePointsFile(PointsFileToCsv(slices, pattern), "memory", pattern);
  ASSERT_EQ(read.slices.size(), slices.size());
  EXPECT_TRUE(read.hasLabels);
  EXPECT_TRUE(read.hasNormals);
  EXPECT_EQ(read.sliceIds[1], "1");
  for (std::size_t k = 0; k < slices.size(); ++k)
  {
    ASSERT_EQ(read.slices[k].points.size(), slices[k].points.size());
    EXPECT_NEAR(std::abs(read.slices[k].plane.Normal().dot(slices[k].plane.Normal())), 1.0, 1e-12);
    // The plane read contains the original plane's origin.
    EXPECT_NEAR((slices[k].plane.origin - read.slices[k].plane.origin).dot(slices[k].plane.Normal()), 0.0, 1e-9);
    for (std::size_t p = 0; p < slices[k].points.size(); ++p)
    {
      EXPECT_EQ(read.slices[k].points[p].label, slices[k].points[p].label);
      EXPECT_LT((read.slices[k].points[p].position - slices[k].points[p].position).norm(), 1e-12);
    }
  }
}

TEST(PointsFile, FittedPlanesRecoverThePoseWithThePaperAlgorithm)
{
  const FiducialPattern               pattern = FiducialPattern::Paper();
  std::string                         csv = "# measured elsewhere\nSlice, X, Y, Z, Fiducial\n";
  const std::vector<SliceObservation> slices = SomeSlices(pattern, true);
  for (std::size_t k = 0; k < slices.size(); ++k)
  {
    for (const ObservedPoint & p : slices[k].points)
    {
      csv += "s" + std::to_string(k) + "," + std::to_string(p.position.x()) + "," + std::to_string(p.position.y()) +
             "," + std::to_string(p.position.z()) + "," + pattern.GetFiducials()[p.label].name + "\n";
    }
  }
  const PointsFile read = ParsePointsFile(csv, "memory", pattern);
  EXPECT_FALSE(read.hasNormals);
  EXPECT_EQ(read.sliceIds[2], "s2");
  SolverOptions options;
  options.algorithm = Algorithm::PaperJoint;
  options.start = StartingPoint::MidLengthHorn;
  options.residualTolerance = 1e-4; // the CSV keeps 6 decimals
  const PoseResult result = SolvePose(pattern, read.slices, options);
  ASSERT_TRUE(result.Succeeded()) << result.message;
  // std::to_string keeps 6 decimals: 1e-6 mm of rounding.
  EXPECT_LT(cfr::testing::PoseErrors(SomePose(), result.deviceFromImage).second, 1e-3);
}

TEST(PointsFile, ErrorsNameTheLineAndTheFault)
{
  const FiducialPattern pattern = FiducialPattern::Paper();
  const auto            message = [&](const std::string & csv) {
    try
    {
      ParsePointsFile(csv, "pts.csv", pattern);
    }
    catch (const PointsFileError & e)
    {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("").find("pts.csv: is empty"), std::string::npos);
  EXPECT_NE(message("slice,x,y\n").find("no \"z\" column"), std::string::npos);
  EXPECT_NE(message("slice,x,y,z,colour\n").find("unknown column \"colour\""), std::string::npos);
  EXPECT_NE(message("slice,x,y,z\n1,0,0,zero\n").find("pts.csv:2: z = \"zero\""), std::string::npos);
  EXPECT_NE(message("slice,x,y,z\n1,0,0\n").find("pts.csv:2: has 3 fields"), std::string::npos);
  EXPECT_NE(message("slice,x,y,z\n1,0,0,0\n1,1,0,0\n").find("needs 3 non-collinear"), std::string::npos);
  EXPECT_NE(message("slice,x,y,z\n1,0,0,0\n1,1,0,0\n1,2,0,0\n").find("collinear"), std::string::npos);
  EXPECT_NE(message("slice,x,y,z\n1,0,0,0\n1,10,0,0\n1,0,10,0\n1,10,10,4\n").find("off the plane"), std::string::npos);
  EXPECT_NE(message("slice,x,y,z,fiducial\n1,0,0,0,helix9\n").find("\"helix9\" is not in pattern \"paper\""),
            std::string::npos);
  EXPECT_NE(message("slice,x,y,z,nx,ny,nz\n1,0,0,0,0,0,1\n1,1,0,0,0,1,0\n").find("two different normals"),
            std::string::npos);
  EXPECT_NE(message("slice,x,y,z,nx,ny\n").find("all three of nx,ny,nz"), std::string::npos);
}

namespace
{
std::string
Refusal(const std::string & csv)
{
  try
  {
    ParsePointsFile(csv, "pts.csv", FiducialPattern::Paper());
  }
  catch (const PointsFileError & e)
  {
    return e.what();
  }
  return "no error";
}

const std::string Triangle = "1,0,0,0\n1,10,0,0\n1,0,10,0\n";
} // namespace

TEST(PointsFile, AByteOrderMarkIsAccepted)
{
  const PointsFile read = ParsePointsFile("\xEF\xBB\xBFslice,x,y,z\n" + Triangle, "pts.csv", FiducialPattern::Paper());
  ASSERT_EQ(read.slices.size(), 1u);
  EXPECT_EQ(read.slices[0].points.size(), 3u);
}

TEST(PointsFile, BinaryAndUtf16TextAreRefusedAsSuch)
{
  EXPECT_NE(Refusal(std::string("slice,x,y,z\n1,0\0junk,0,0\n", 24)).find("pts.csv: holds a NUL byte on line 2"),
            std::string::npos)
    << Refusal(std::string("slice,x,y,z\n1,0\0junk,0,0\n", 24));
  EXPECT_NE(Refusal("\xFF\xFEs\0l\0").find("pts.csv: is UTF-16 text; save it as UTF-8"), std::string::npos);
}

TEST(PointsFile, OutOfRangeNumbersAreNamedAsSuch)
{
  EXPECT_NE(Refusal("slice,x,y,z\n1,1e308,0,0\n")
              .find("pts.csv:2: x = \"1e308\" is out of range: it must lie within ±1e+06 mm"),
            std::string::npos)
    << Refusal("slice,x,y,z\n1,1e308,0,0\n");
  EXPECT_NE(
    Refusal("slice,x,y,z\n1,0,1e309,0\n").find("pts.csv:2: y = \"1e309\" is out of range: it overflows a double"),
    std::string::npos);
  EXPECT_NE(Refusal("slice,x,y,z\n1,0,0,-inf\n").find("z = \"-inf\" is out of range"), std::string::npos);
  EXPECT_NE(Refusal("slice,x,y,z\n1,0,0,nan\n").find("z = \"nan\" is not a number"), std::string::npos);
  EXPECT_NE(Refusal("slice,x,y,z,weight\n1,0,0,0,1e300\n").find("weight = \"1e300\" is out of range"),
            std::string::npos);
  // An underflow is a zero, not an error.
  const PointsFile read =
    ParsePointsFile("slice,x,y,z\n1,1e-400,0,0\n1,10,0,0\n1,0,10,0\n", "pts.csv", FiducialPattern::Paper());
  EXPECT_EQ(read.slices[0].points[0].position.x(), 0.0);
}

TEST(PointsFile, NormalsOfAnySizeAreDirections)
{
  for (const char * n : { "1e308,1e308,1e308", "1.7e308,1.7e308,1.7e308", "1e-320,1e-320,1e-320", "2,2,2" })
  {
    const std::string csv = "slice,x,y,z,nx,ny,nz\n1,0,0,0," + std::string(n) + "\n1,1,-1,0," + n + "\n";
    const PointsFile  read = ParsePointsFile(csv, "pts.csv", FiducialPattern::Paper());
    ASSERT_EQ(read.slices.size(), 1u) << n;
    EXPECT_NEAR((read.slices[0].plane.Normal() - Vector3(1, 1, 1) / std::sqrt(3.0)).norm(), 0.0, 1e-15) << n;
  }
  EXPECT_NE(Refusal("slice,x,y,z,nx,ny,nz\n1,0,0,0,0,0,0\n").find("pts.csv:2: the normal nx,ny,nz is zero"),
            std::string::npos);
}

TEST(PointsFile, SliceIdsWithCommasOrAHashReadBack)
{
  const FiducialPattern          pattern = FiducialPattern::Paper();
  const std::vector<std::string> ids = { "a,b", "#3", "plain" };
  const PointsFile read = ParsePointsFile(PointsFileToCsv(SomeSlices(pattern, true), pattern, ids), "memory", pattern);
  EXPECT_EQ(read.sliceIds, ids);
}

TEST(PointsFile, WriteIsAtomicAndReadsBack)
{
  const FiducialPattern pattern = FiducialPattern::Paper();
  const std::string     path = std::string(CFR_TEST_TEMP) + "/points.csv";
  WritePointsFile(SomeSlices(pattern, false), pattern, path, { "a", "b", "c" });
  EXPECT_FALSE(std::ifstream(path + ".partial"));
  const PointsFile read = ReadPointsFile(path, pattern);
  EXPECT_EQ(read.sliceIds, (std::vector<std::string>{ "a", "b", "c" }));
  EXPECT_EQ(read.slices[0].points[0].label, -1);
  EXPECT_THROW(ReadPointsFile(path + ".missing", pattern), PointsFileError);
  EXPECT_THROW(WriteFileAtomically(std::string(CFR_TEST_TEMP) + "/no/such/dir/x.csv", "x"), std::runtime_error);
}
