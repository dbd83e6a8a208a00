/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "itkCurveFiducialQCPicture.h"

#include "cfrFileUtilities.h"
#include "itkCurveFiducialPixelTypes.h"

#include "itkImageFileWriter.h"
#include "itkLinearInterpolateImageFunction.h"
#include "itkPNGImageIO.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iomanip>
#include <map>
#include <sstream>

namespace itk
{
namespace
{
using Pixel = CurveFiducialQCPixelType;

// The built-in 5×7 font: seven rows per glyph, bit 4 the leftmost column.
struct Glyph
{
  char          c;
  unsigned char rows[7];
};
const Glyph Font[] = {
  { ' ', { 0, 0, 0, 0, 0, 0, 0 } },
  { '0', { 0x0e, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0e } },
  { '1', { 0x04, 0x0c, 0x04, 0x04, 0x04, 0x04, 0x0e } },
  { '2', { 0x0e, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1f } },
  { '3', { 0x1f, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0e } },
  { '4', { 0x02, 0x06, 0x0a, 0x12, 0x1f, 0x02, 0x02 } },
  { '5', { 0x1f, 0x10, 0x1e, 0x01, 0x01, 0x11, 0x0e } },
  { '6', { 0x06, 0x08, 0x10, 0x1e, 0x11, 0x11, 0x0e } },
  { '7', { 0x1f, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08 } },
  { '8', { 0x0e, 0x11, 0x11, 0x0e, 0x11, 0x11, 0x0e } },
  { '9', { 0x0e, 0x11, 0x11, 0x0f, 0x01, 0x02, 0x0c } },
  { 'A', { 0x0e, 0x11, 0x11, 0x1f, 0x11, 0x11, 0x11 } },
  { 'B', { 0x1e, 0x11, 0x11, 0x1e, 0x11, 0x11, 0x1e } },
  { 'C', { 0x0e, 0x11, 0x10, 0x10, 0x10, 0x11, 0x0e } },
  { 'D', { 0x1c, 0x12, 0x11, 0x11, 0x11, 0x12, 0x1c } },
  { 'E', { 0x1f, 0x10, 0x10, 0x1e, 0x10, 0x10, 0x1f } },
  { 'F', { 0x1f, 0x10, 0x10, 0x1e, 0x10, 0x10, 0x10 } },
  { 'G', { 0x0e, 0x11, 0x10, 0x17, 0x11, 0x11, 0x0f } },
  { 'H', { 0x11, 0x11, 0x11, 0x1f, 0x11, 0x11, 0x11 } },
  { 'I', { 0x0e, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0e } },
  { 'J', { 0x07, 0x02, 0x02, 0x02, 0x02, 0x12, 0x0c } },
  { 'K', { 0x11, 0x12, 0x14, 0x18, 0x14, 0x12, 0x11 } },
  { 'L', { 0x10, 0x10, 0x10, 0x10, 0x10, 0x10, 0x1f } },
  { 'M', { 0x11, 0x1b, 0x15, 0x15, 0x11, 0x11, 0x11 } },
  { 'N', { 0x11, 0x11, 0x19, 0x15, 0x13, 0x11, 0x11 } },
  { 'O', { 0x0e, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0e } },
  { 'P', { 0x1e, 0x11, 0x11, 0x1e, 0x10, 0x10, 0x10 } },
  { 'Q', { 0x0e, 0x11, 0x11, 0x11, 0x15, 0x12, 0x0d } },
  { 'R', { 0x1e, 0x11, 0x11, 0x1e, 0x14, 0x12, 0x11 } },
  { 'S', { 0x0f, 0x10, 0x10, 0x0e, 0x01, 0x01, 0x1e } },
  { 'T', { 0x1f, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04 } },
  { 'U', { 0x11, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0e } },
  { 'V', { 0x11, 0x11, 0x11, 0x11, 0x11, 0x0a, 0x04 } },
  { 'W', { 0x11, 0x11, 0x11, 0x15, 0x15, 0x15, 0x0a } },
  { 'X', { 0x11, 0x11, 0x0a, 0x04, 0x0a, 0x11, 0x11 } },
  { 'Y', { 0x11, 0x11, 0x0a, 0x04, 0x04, 0x04, 0x04 } },
  { 'Z', { 0x1f, 0x01, 0x02, 0x04, 0x08, 0x10, 0x1f } },
  { '.', { 0x00, 0x00, 0x00, 0x00, 0x00, 0x0c, 0x0c } },
  { ',', { 0x00, 0x00, 0x00, 0x00, 0x0c, 0x04, 0x08 } },
  { ':', { 0x00, 0x0c, 0x0c, 0x00, 0x0c, 0x0c, 0x00 } },
  { '-', { 0x00, 0x00, 0x00, 0x1f, 0x00, 0x00, 0x00 } },
  { '+', { 0x00, 0x04, 0x04, 0x1f, 0x04, 0x04, 0x00 } },
  { '/', { 0x00, 0x01, 0x02, 0x04, 0x08, 0x10, 0x00 } },
  { '(', { 0x02, 0x04, 0x08, 0x08, 0x08, 0x04, 0x02 } },
  { ')', { 0x08, 0x04, 0x02, 0x02, 0x02, 0x04, 0x08 } },
  { '=', { 0x00, 0x00, 0x1f, 0x00, 0x1f, 0x00, 0x00 } },
  { '_', { 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x1f } },
  { '%', { 0x18, 0x19, 0x02, 0x04, 0x08, 0x13, 0x03 } },
  { '#', { 0x0a, 0x0a, 0x1f, 0x0a, 0x1f, 0x0a, 0x0a } },
  { '?', { 0x0e, 0x11, 0x01, 0x02, 0x04, 0x00, 0x04 } },
  { '!', { 0x04, 0x04, 0x04, 0x04, 0x04, 0x00, 0x04 } },
  { '*', { 0x00, 0x04, 0x15, 0x0e, 0x15, 0x04, 0x00 } },
  { '<', { 0x02, 0x04, 0x08, 0x10, 0x08, 0x04, 0x02 } },
  { '>', { 0x08, 0x04, 0x02, 0x01, 0x02, 0x04, 0x08 } },
  { '|', { 0x04, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04 } },
};

const unsigned char *
FindGlyph(char c)
{
  const char upper = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  for (const Glyph & g : Font)
  {
    if (g.c == upper)
    {
      return g.rows;
    }
  }
  return FindGlyph('?');
}

Pixel
Colour(unsigned char r, unsigned char g, unsigned char b)
{
  Pixel p;
  p.Set(r, g, b);
  return p;
}

void
Plot(CurveFiducialQCImageType * picture, long x, long y, const Pixel & colour)
{
  const auto size = picture->GetLargestPossibleRegion().GetSize();
  if (x >= 0 && y >= 0 && x < static_cast<long>(size[0]) && y < static_cast<long>(size[1]))
  {
    picture->SetPixel({ { x, y } }, colour);
  }
}

void
FillRectangle(CurveFiducialQCImageType * picture, long x0, long y0, long x1, long y1, const Pixel & colour)
{
  for (long y = y0; y < y1; ++y)
  {
    for (long x = x0; x < x1; ++x)
    {
      Plot(picture, x, y, colour);
    }
  }
}

// Markers two pixels thick, so they stay visible on a busy image.
void
DrawPlus(CurveFiducialQCImageType * picture, double x, double y, double r, const Pixel & colour)
{
  for (double d : { -0.5, 0.5 })
  {
    DrawQCLine(picture, x - r, y + d, x + r, y + d, colour);
    DrawQCLine(picture, x + d, y - r, x + d, y + r, colour);
  }
}

void
DrawX(CurveFiducialQCImageType * picture, double x, double y, double r, const Pixel & colour)
{
  for (double d : { -0.5, 0.5 })
  {
    DrawQCLine(picture, x - r + d, y - r, x + r + d, y + r, colour);
    DrawQCLine(picture, x - r + d, y + r, x + r + d, y - r, colour);
  }
}

// Text with a one-pixel dark outline, readable on any background.
int
DrawOutlinedText(CurveFiducialQCImageType * picture, int x, int y, const std::string & text, const Pixel & colour,
                 int scale)
{
  const Pixel shadow = Colour(0, 0, 0);
  for (int dy = -1; dy <= 1; ++dy)
  {
    for (int dx = -1; dx <= 1; ++dx)
    {
      if (dx || dy)
      {
        DrawQCText(picture, x + dx, y + dy, text, shadow, scale);
      }
    }
  }
  return DrawQCText(picture, x, y, text, colour, scale);
}

std::string
Fixed(double v, int digits)
{
  std::ostringstream out;
  out << std::fixed << std::setprecision(digits) << v;
  return out.str();
}
} // namespace

void
DrawQCLine(CurveFiducialQCImageType * picture, double x0, double y0, double x1, double y1, const Pixel & colour)
{
  const double length = std::max(std::abs(x1 - x0), std::abs(y1 - y0));
  const int    steps = std::max(1, static_cast<int>(std::ceil(length)));
  for (int i = 0; i <= steps; ++i)
  {
    const double t = static_cast<double>(i) / steps;
    Plot(picture, std::lround(x0 + t * (x1 - x0)), std::lround(y0 + t * (y1 - y0)), colour);
  }
}

void
DrawQCCircle(CurveFiducialQCImageType * picture, double cx, double cy, double radius, const Pixel & colour)
{
  const int steps = std::max(16, static_cast<int>(std::ceil(2 * 3.14159265358979 * radius * 1.5)));
  for (int i = 0; i < steps; ++i)
  {
    const double a = 2 * 3.14159265358979 * i / steps;
    Plot(picture, std::lround(cx + radius * std::cos(a)), std::lround(cy + radius * std::sin(a)), colour);
  }
}

int
DrawQCText(CurveFiducialQCImageType * picture, int x, int y, const std::string & text, const Pixel & colour, int scale)
{
  int cursor = x;
  for (char c : text)
  {
    const unsigned char * rows = FindGlyph(c);
    for (int r = 0; r < 7; ++r)
    {
      for (int b = 0; b < 5; ++b)
      {
        if (rows[r] & (0x10 >> b))
        {
          FillRectangle(
            picture, cursor + b * scale, y + r * scale, cursor + (b + 1) * scale, y + (r + 1) * scale, colour);
        }
      }
    }
    cursor += 6 * scale;
  }
  return cursor - x;
}

namespace
{
// The montage's steps: which slices, one tile per slice laid out on one scale, each tile drawn.

// A refused result (no frame, does not fit, search spent) still has its best hypothesis to show.
bool
HasPose(const cfr::PoseResult & result)
{
  return result.status == cfr::PoseStatus::Converged || result.status == cfr::PoseStatus::Ambiguous ||
         result.status == cfr::PoseStatus::NotConverged ||
         std::any_of(result.slices.begin(), result.slices.end(), [](const cfr::SliceResult & s) { return s.used; });
}

// The slices used; without a pose, those with detections; at most maximumSlices, evenly spread.
std::vector<std::size_t>
ChooseSlices(const std::vector<cfr::SliceObservation> & slices, const cfr::PoseResult & result, bool posed,
             unsigned int maximumSlices)
{
  std::vector<std::size_t> chosen;
  for (std::size_t k = 0; k < slices.size(); ++k)
  {
    const bool used = k < result.slices.size() && result.slices[k].used;
    if ((posed && used) || (!posed && !slices[k].points.empty()))
    {
      chosen.push_back(k);
    }
  }
  if (chosen.size() > maximumSlices && maximumSlices > 0)
  {
    std::vector<std::size_t> subset;
    for (unsigned int i = 0; i < maximumSlices; ++i)
    {
      subset.push_back(chosen[i * (chosen.size() - 1) / std::max(1u, maximumSlices - 1)]);
    }
    subset.erase(std::unique(subset.begin(), subset.end()), subset.end());
    chosen = subset;
  }
  return chosen;
}

/** One tile: its slice, the centre of what it shows (plane coordinates), the predicted crossings. */
struct Tile
{
  std::size_t                k;
  cfr::Vector2               centre;
  std::vector<cfr::Crossing> crossings;
};

// Per tile what to draw, centred on its marks; `extent` the largest span of marks (mm).
std::vector<Tile>
MakeTiles(const std::vector<std::size_t> & chosen, const cfr::FiducialPattern & pattern,
          const std::vector<cfr::SliceObservation> & slices, const cfr::PoseResult & result, bool posed,
          double & extent)
{
  std::vector<Tile> tiles;
  extent = 0;
  for (std::size_t k : chosen)
  {
    Tile                      t{ k, cfr::Vector2::Zero(), {} };
    const cfr::ImagePlane &   plane = slices[k].plane;
    std::vector<cfr::Vector2> marks;
    if (posed)
    {
      t.crossings = cfr::ComputeCrossings(pattern, result.deviceFromImage, plane);
      for (const cfr::Crossing & c : t.crossings)
      {
        marks.push_back(plane.ToPlane(c.imagePoint));
      }
    }
    for (const cfr::ObservedPoint & p : slices[k].points)
    {
      marks.push_back(plane.ToPlane(p.position));
    }
    if (marks.empty())
    {
      marks.push_back(cfr::Vector2::Zero());
    }
    cfr::Vector2 lo = marks.front(), hi = marks.front();
    for (const cfr::Vector2 & m : marks)
    {
      lo = lo.cwiseMin(m);
      hi = hi.cwiseMax(m);
    }
    t.centre = 0.5 * (lo + hi);
    extent = std::max(extent, (hi - lo).maxCoeff());
    tiles.push_back(t);
  }
  return tiles;
}

/** The montage's geometry: one scale for every tile, so sizes compare across slices. */
struct Layout
{
  static constexpr int               gap = 2, legendHeight = 24;
  int                                tileSize = 0, columns = 1, rows = 1;
  double                             mmPerPixel = 1;
  CurveFiducialQCImageType::SizeType size;

  int
  X0(std::size_t i) const
  {
    return gap + static_cast<int>(i % columns) * (tileSize + gap);
  }
  int
  Y0(std::size_t i) const
  {
    return gap + static_cast<int>(i / columns) * (tileSize + gap);
  }
};

Layout
LayOut(std::size_t numberOfTiles, double extent, const cfr::FiducialPattern & pattern,
       const CurveFiducialQCOptions & options)
{
  Layout       layout;
  const double margin = std::max(10.0, 4 * pattern.GetTubeDiameter());
  const double fov = options.fieldOfView > 0 ? options.fieldOfView : extent + 2 * margin;
  layout.tileSize = static_cast<int>(std::max(64u, options.tileSize));
  layout.mmPerPixel = fov / layout.tileSize;
  const int n = std::max<int>(1, static_cast<int>(numberOfTiles));
  layout.columns = options.columns > 0 ? static_cast<int>(options.columns) : static_cast<int>(std::ceil(std::sqrt(n)));
  layout.rows = (n + layout.columns - 1) / layout.columns;
  // Wide enough for the legend even with one tile, and for a refusal's title after it.
  const int legendWidth =
    std::max(6 * 92 + 60, 6 * (80 + static_cast<int>(pattern.GetName().size() + options.title.size())));
  layout.size[0] = std::max(layout.columns * (layout.tileSize + Layout::gap) + Layout::gap, legendWidth);
  layout.size[1] = layout.rows * (layout.tileSize + Layout::gap) + Layout::gap + Layout::legendHeight;
  return layout;
}

/** Where a tile lies in the picture, and the map from its slice's plane to its pixels. */
struct TileFrame
{
  const cfr::ImagePlane & plane;
  cfr::Vector2            centre;
  int                     x0, y0, tileSize;
  double                  mmPerPixel;

  void
  ToPixel(const cfr::Vector3 & p, double & x, double & y) const
  {
    const cfr::Vector2 q = plane.ToPlane(p) - centre;
    x = x0 + tileSize / 2.0 + q.x() / mmPerPixel;
    y = y0 + tileSize / 2.0 + q.y() / mmPerPixel;
  }
};

// Where a text `characters` long goes so that it stays inside the tile: at (x, y) if it fits,
// else moved in (its outline included).
void
KeepTextInTile(const TileFrame & f, std::size_t characters, int & x, int & y)
{
  const int width = 6 * static_cast<int>(characters), height = 7;
  x = std::max(f.x0 + 1, std::min(x, f.x0 + f.tileSize - 1 - width));
  y = std::max(f.y0 + 1, std::min(y, f.y0 + f.tileSize - 1 - height));
}

/** The image sampled on a tile's plane: per pixel its value and whether it lies in the image. */
struct PlaneSamples
{
  std::vector<float> values;
  std::vector<char>  inside;
  float              lo = 0, hi = 1; // the window: the samples' 1st and 99.5th percentiles
};

template <typename TImage>
PlaneSamples
SampleOnPlane(const TImage * image, const TileFrame & f)
{
  auto interpolator = LinearInterpolateImageFunction<TImage, double>::New();
  interpolator->SetInputImage(image);
  const int    tileSize = f.tileSize;
  PlaneSamples samples;
  samples.values.assign(static_cast<std::size_t>(tileSize) * tileSize, 0.0f);
  samples.inside.assign(samples.values.size(), 0);
  std::vector<float> sorted;
  for (int y = 0; y < tileSize; ++y)
  {
    for (int x = 0; x < tileSize; ++x)
    {
      const cfr::Vector2 q =
        f.centre + cfr::Vector2((x + 0.5 - tileSize / 2.0) * f.mmPerPixel, (y + 0.5 - tileSize / 2.0) * f.mmPerPixel);
      const cfr::Vector3         p = f.plane.FromPlane(q);
      typename TImage::PointType point;
      point[0] = p.x();
      point[1] = p.y();
      point[2] = p.z();
      ContinuousIndex<double, 3> index;
      image->TransformPhysicalPointToContinuousIndex(point, index);
      if (interpolator->IsInsideBuffer(index))
      {
        const std::size_t j = static_cast<std::size_t>(y) * tileSize + x;
        samples.values[j] = static_cast<float>(interpolator->EvaluateAtContinuousIndex(index));
        samples.inside[j] = 1;
        sorted.push_back(samples.values[j]);
      }
    }
  }
  if (!sorted.empty())
  {
    std::sort(sorted.begin(), sorted.end());
    samples.lo = sorted[sorted.size() / 100];
    const float hi = sorted[std::min(sorted.size() - 1, sorted.size() * 995 / 1000)];
    samples.hi = hi > samples.lo ? hi : samples.lo + 1;
  }
  return samples;
}

// The image on the slice plane, windowed on its own percentiles; dark blue outside it, black without an image.
void
DrawSliceImage(CurveFiducialQCImageType * picture, const ImageBase<3> * image, const TileFrame & f)
{
  PlaneSamples samples;
  if (image)
  {
    VisitCurveFiducialImage(image, [&](const auto * typed) { samples = SampleOnPlane(typed, f); });
  }
  const Pixel outside = Colour(0, 0, 60);
  for (int y = 0; y < f.tileSize; ++y)
  {
    for (int x = 0; x < f.tileSize; ++x)
    {
      const std::size_t j = static_cast<std::size_t>(y) * f.tileSize + x;
      Pixel             p = Colour(0, 0, 0);
      if (image && !samples.inside[j])
      {
        p = outside;
      }
      else if (image)
      {
        const auto g = static_cast<unsigned char>(
          std::clamp((samples.values[j] - samples.lo) / (samples.hi - samples.lo), 0.0f, 1.0f) * 255);
        p = Colour(g, g, g);
      }
      Plot(picture, f.x0 + x, f.y0 + y, p);
    }
  }
}

const Pixel QCGreen = Colour(60, 230, 60), QCRed = Colour(255, 60, 60), QCCyan = Colour(0, 220, 255),
            QCWhite = Colour(255, 255, 255);

// The predicted crossings: circles of the tube's diameter, labelled with their fiducial.
void
DrawCrossings(CurveFiducialQCImageType * picture, const cfr::FiducialPattern & pattern, const Tile & t,
              const TileFrame & f)
{
  const double tubeRadius = std::max(4.0, 0.5 * pattern.GetTubeDiameter() / f.mmPerPixel);
  for (const cfr::Crossing & c : t.crossings)
  {
    double x, y;
    f.ToPixel(c.imagePoint, x, y);
    DrawQCCircle(picture, x, y, tubeRadius, QCCyan);
    DrawQCCircle(picture, x, y, tubeRadius + 1, QCCyan);
    const std::string & name = pattern.GetFiducials()[c.fiducial].name;
    // Up and to the right of the circle; to its left where the tile's right edge would cut it.
    int lx = static_cast<int>(x + tubeRadius + 3), ly = static_cast<int>(y - tubeRadius - 7);
    if (lx + 6 * static_cast<int>(name.size()) > f.x0 + f.tileSize - 1)
    {
      lx = static_cast<int>(x - tubeRadius - 3) - 6 * static_cast<int>(name.size());
    }
    KeepTextInTile(f, name.size(), lx, ly);
    DrawOutlinedText(picture, lx, ly, name, QCCyan, 1);
  }
}

// The detections: used ones green +, rejected ones red x.
void
DrawDetections(CurveFiducialQCImageType * picture, const cfr::SliceObservation & obs, const cfr::SliceResult * sr,
               bool posed, const TileFrame & f)
{
  for (std::size_t p = 0; p < obs.points.size(); ++p)
  {
    double x, y;
    f.ToPixel(obs.points[p].position, x, y);
    const int label = sr && p < sr->labels.size() ? sr->labels[p] : -1;
    if (posed && label < 0)
    {
      DrawX(picture, x, y, 5, QCRed);
    }
    else
    {
      DrawPlus(picture, x, y, 6, QCGreen);
    }
  }
}

// The title (slice, points used of found, RMS residual) and a 10 mm scale bar.
void
DrawTitleAndScale(CurveFiducialQCImageType * picture, const std::string & name, const cfr::SliceObservation & obs,
                  const cfr::SliceResult * sr, const TileFrame & f)
{
  // As much of the title as the tile is wide for: the slice, then the points, then the RMS.
  std::string title = "SLICE " + name;
  if (sr)
  {
    const std::string points =
      "  " + std::to_string(sr->pointsUsed) + "/" + std::to_string(obs.points.size()) + " USED";
    const std::string rms = sr->used ? "  RMS " + Fixed(sr->rmsResidual, 2) + " MM" : "";
    const auto        fits = [&](const std::string & t) { return 6 * static_cast<int>(t.size()) <= f.tileSize - 6; };
    title = fits(title + points + rms) ? title + points + rms : (fits(title + points) ? title + points : title);
  }
  int tx = f.x0 + 4, ty = f.y0 + 4;
  KeepTextInTile(f, title.size(), tx, ty);
  DrawOutlinedText(picture, tx, ty, title, QCWhite, 1);
  const int bar = static_cast<int>(std::lround(10.0 / f.mmPerPixel));
  FillRectangle(picture, f.x0 + 6, f.y0 + f.tileSize - 8, f.x0 + 6 + bar, f.y0 + f.tileSize - 6, QCWhite);
  DrawOutlinedText(picture, f.x0 + 10 + bar, f.y0 + f.tileSize - 12, "10 MM", QCWhite, 1);
}

// The legend along the bottom, with the pattern and the registration's status.
void
DrawLegend(CurveFiducialQCImageType * picture, const Layout & layout, const cfr::FiducialPattern & pattern,
           const cfr::PoseResult & result, bool posed, const std::string & title)
{
  const int ly = static_cast<int>(layout.size[1]) - Layout::legendHeight + 6;
  int       lx = 8;
  DrawPlus(picture, lx + 6, ly + 3, 6, QCGreen);
  lx += 30 + DrawQCText(picture, lx + 16, ly, "DETECTED, USED", QCWhite, 1);
  DrawX(picture, lx + 6, ly + 3, 5, QCRed);
  lx += 30 + DrawQCText(picture, lx + 16, ly, "REJECTED", QCWhite, 1);
  DrawQCCircle(picture, lx + 6, ly + 3, 5, QCCyan);
  lx += 30 + DrawQCText(picture, lx + 16, ly, "PREDICTED BY THE REGISTERED PATTERN", QCWhite, 1);
  const std::string status =
    std::string(cfr::ToString(result.status)) + (posed ? "  RMS " + Fixed(result.rmsResidual, 2) + " MM" : "");
  DrawQCText(picture, lx + 20, ly, pattern.GetName() + "  " + (title.empty() ? status : title), QCWhite, 1);
}
} // namespace

CurveFiducialQCImageType::Pointer
RenderCurveFiducialQCPicture(const ImageBase<3> * image, const cfr::FiducialPattern & pattern,
                             const std::vector<cfr::SliceObservation> & slices, const cfr::PoseResult & result,
                             const CurveFiducialQCOptions & options)
{
  const bool        posed = HasPose(result);
  double            extent = 0;
  std::vector<Tile> tiles =
    MakeTiles(ChooseSlices(slices, result, posed, options.maximumSlices), pattern, slices, result, posed, extent);
  const Layout layout = LayOut(tiles.size(), extent, pattern, options);

  CurveFiducialQCImageType::Pointer picture = CurveFiducialQCImageType::New();
  picture->SetRegions(layout.size);
  picture->Allocate();
  picture->FillBuffer(Colour(40, 40, 40));
  for (std::size_t i = 0; i < tiles.size(); ++i)
  {
    const Tile &                  t = tiles[i];
    const cfr::SliceObservation & obs = slices[t.k];
    const cfr::SliceResult *      sr = t.k < result.slices.size() ? &result.slices[t.k] : nullptr;
    const TileFrame frame{ obs.plane, t.centre, layout.X0(i), layout.Y0(i), layout.tileSize, layout.mmPerPixel };
    DrawSliceImage(picture, image, frame);
    DrawCrossings(picture, pattern, t, frame);
    DrawDetections(picture, obs, sr, posed, frame);
    DrawTitleAndScale(
      picture, t.k < options.sliceNames.size() ? options.sliceNames[t.k] : std::to_string(t.k), obs, sr, frame);
  }
  DrawLegend(picture, layout, pattern, result, posed, options.title);
  return picture;
}

void
WriteCurveFiducialQCPicture(const CurveFiducialQCImageType * picture, const std::string & path)
{
  auto writer = ImageFileWriter<CurveFiducialQCImageType>::New();
  writer->SetInput(picture);
  writer->SetImageIO(PNGImageIO::New());
  try
  {
    cfr::WriteThroughTemporary(path, [&](const std::string & temporary) {
      writer->SetFileName(temporary);
      writer->Update();
    });
  }
  catch (const ExceptionObject & e)
  {
    itkGenericExceptionMacro(<< path << ": cannot write the QC picture: " << e.GetDescription());
  }
  catch (const std::runtime_error & e)
  {
    itkGenericExceptionMacro(<< e.what());
  }
}

} // namespace itk
