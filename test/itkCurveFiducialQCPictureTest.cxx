/*=========================================================================
 *  CurveFiducialRegistration — tests of the QC picture.
 *=========================================================================*/
#include "itkCurveFiducialQCPicture.h"

#include "cfrTestUtilities.h"

#include "itkImageFileReader.h"
#include "itkImageRegionConstIterator.h"
#include "itkImageRegionIterator.h"

#include <gtest/gtest.h>

#include <fstream>

namespace
{
using Picture = itk::CurveFiducialQCImageType;

int
CountColour(const Picture * picture, unsigned char r, unsigned char g, unsigned char b)
{
  int n = 0;
  for (itk::ImageRegionConstIterator<Picture> it(picture, picture->GetLargestPossibleRegion()); !it.IsAtEnd(); ++it)
  {
    n += it.Get()[0] == r && it.Get()[1] == g && it.Get()[2] == b;
  }
  return n;
}

// A labelled scene: three axial slices of the paper's frame, one stray point in the middle one.
struct Scene
{
  cfr::FiducialPattern               pattern = cfr::FiducialPattern::Paper();
  std::vector<cfr::SliceObservation> slices;
  cfr::PoseResult                    result;
  Scene()
  {
    result.deviceFromImage.b = { 0, 0, 30 };
    result.status = cfr::PoseStatus::Converged;
    for (double z : { -10.0, 0.0, 10.0 })
    {
      cfr::ImagePlane plane; // axial: u = x to the right, v = y down
      plane.origin = { 0, 0, z };
      slices.push_back(cfr::testing::SimulateSlice(pattern, result.deviceFromImage, plane));
    }
    cfr::ObservedPoint stray;
    stray.position = { 5, 5, 0 };
    slices[1].points.push_back(stray);
    result.slices.resize(3);
    for (std::size_t k = 0; k < 3; ++k)
    {
      for (const cfr::ObservedPoint & p : slices[k].points)
      {
        result.slices[k].labels.push_back(p.label);
      }
      result.slices[k].used = true;
      result.slices[k].pointsUsed = 5;
    }
  }
};
} // namespace

TEST(CurveFiducialQCPicture, TextAndShapesLandWhereAsked)
{
  Picture::Pointer p = Picture::New();
  p->SetRegions(Picture::SizeType{ { 80, 20 } });
  p->Allocate();
  p->FillBuffer(itk::CurveFiducialQCPixelType(static_cast<unsigned char>(0)));
  itk::CurveFiducialQCPixelType white;
  white.Set(255, 255, 255);
  EXPECT_EQ(itk::DrawQCText(p, 2, 2, "AB1", white, 1), 18);
  // 'A' has its apex in the middle column of the top row, and nothing at the top-left corner.
  EXPECT_EQ(p->GetPixel({ { 4, 2 } })[0], 255);
  EXPECT_EQ(p->GetPixel({ { 2, 2 } })[0], 0);
  const int lit = CountColour(p, 255, 255, 255);
  EXPECT_GT(lit, 20);
  // Lower case draws as upper case; clipping leaves the picture intact.
  itk::DrawQCText(p, 2, 2, "ab1", white, 1);
  EXPECT_EQ(CountColour(p, 255, 255, 255), lit);
  itk::DrawQCLine(p, -50, 15, 200, 15, white);
  EXPECT_EQ(p->GetPixel({ { 79, 15 } })[0], 255);
  itk::DrawQCCircle(p, 60, 8, 5, white);
  EXPECT_EQ(p->GetPixel({ { 65, 8 } })[0], 255);
  EXPECT_EQ(p->GetPixel({ { 60, 8 } })[0], 0);
}

TEST(CurveFiducialQCPicture, MontageMarksDetectionsCrossingsAndRejects)
{
  Scene                       scene;
  itk::CurveFiducialQCOptions options;
  options.tileSize = 200;
  Picture::Pointer picture =
    itk::RenderCurveFiducialQCPicture(nullptr, scene.pattern, scene.slices, scene.result, options);
  const auto size = picture->GetLargestPossibleRegion().GetSize();
  // Three tiles: two columns, two rows, plus the legend.
  EXPECT_EQ(size[1], 2u * (200 + 2) + 2 + 24);
  EXPECT_GT(CountColour(picture, 60, 230, 60), 100); // green: detections used
  EXPECT_GT(CountColour(picture, 0, 220, 255), 200); // cyan: predicted crossings
  const int red = CountColour(picture, 255, 60, 60); // red: the one stray point (and the legend's)
  scene.result.slices[1].labels.back() = 0;          // the stray point now counts as used
  Picture::Pointer accepted =
    itk::RenderCurveFiducialQCPicture(nullptr, scene.pattern, scene.slices, scene.result, options);
  EXPECT_GT(red, CountColour(accepted, 255, 60, 60));
}

TEST(CurveFiducialQCPicture, ImageShowsThroughAndPngReadsBack)
{
  Scene scene;
  // A volume with a bright left half: the tile must show it.
  auto image = itk::Image<float, 3>::New();
  image->SetRegions(itk::Image<float, 3>::SizeType{ { 80, 80, 30 } });
  image->SetSpacing(1.0);
  const double origin[3] = { -40, -40, -15 };
  image->SetOrigin(origin);
  image->Allocate();
  image->FillBuffer(0);
  for (itk::ImageRegionIterator<itk::Image<float, 3>> it(image, image->GetLargestPossibleRegion()); !it.IsAtEnd(); ++it)
  {
    it.Set(it.GetIndex()[0] < 40 ? 100.0f : 0.0f);
  }
  itk::CurveFiducialQCOptions options;
  options.tileSize = 160;
  Picture::Pointer picture =
    itk::RenderCurveFiducialQCPicture(image, scene.pattern, scene.slices, scene.result, options);
  // Row 100 of the first tile: left part white (image), right part black.
  EXPECT_EQ(picture->GetPixel({ { 2 + 5, 2 + 100 } })[0], 255);
  EXPECT_EQ(picture->GetPixel({ { 2 + 155, 2 + 100 } })[0], 0);

  const std::string path = std::string(CFR_TEST_TEMP) + "/qc.png";
  itk::WriteCurveFiducialQCPicture(picture, path);
  EXPECT_FALSE(std::ifstream(path + ".partial.png"));
  auto reader = itk::ImageFileReader<Picture>::New();
  reader->SetFileName(path);
  reader->Update();
  EXPECT_EQ(reader->GetOutput()->GetLargestPossibleRegion().GetSize(), picture->GetLargestPossibleRegion().GetSize());
  EXPECT_EQ(reader->GetOutput()->GetPixel({ { 50, 60 } }), picture->GetPixel({ { 50, 60 } }));
  EXPECT_THROW(itk::WriteCurveFiducialQCPicture(picture, std::string(CFR_TEST_TEMP) + "/no/such/dir/qc.png"),
               itk::ExceptionObject);
}

TEST(CurveFiducialQCPicture, LabelsAndTitlesStayInsideTheirTile)
{
  // Small tiles: the fiducials' labels next to crossings near a tile's right edge, and the
  // titles, must not run into the next tile or off the picture. The 2-pixel gaps between
  // tiles keep the background colour only if nothing leaves its tile.
  Scene scene;
  for (unsigned int tileSize : { 64u, 100u, 160u })
  {
    itk::CurveFiducialQCOptions options;
    options.tileSize = tileSize;
    options.columns = 3;
    Picture::Pointer picture =
      itk::RenderCurveFiducialQCPicture(nullptr, scene.pattern, scene.slices, scene.result, options);
    const auto size = picture->GetLargestPossibleRegion().GetSize();
    const int  gap = 2, tilesHigh = int(tileSize) + gap;
    int        spoiled = 0;
    for (int y = 0; y < tilesHigh + gap; ++y)
    {
      for (int x = 0; x < int(size[0]); ++x)
      {
        const bool inTileColumn =
          x >= gap && (x - gap) % (int(tileSize) + gap) < int(tileSize) && x < 3 * (int(tileSize) + gap);
        const bool inTileRow = y >= gap && y < tilesHigh;
        const auto p = picture->GetPixel({ { x, y } });
        if (!(inTileColumn && inTileRow) && !(p[0] == 40 && p[1] == 40 && p[2] == 40))
        {
          ++spoiled;
        }
      }
    }
    EXPECT_EQ(spoiled, 0) << "tile size " << tileSize << ": pixels drawn outside the tiles";
  }
}
