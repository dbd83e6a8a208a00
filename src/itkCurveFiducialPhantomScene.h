/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkCurveFiducialPhantomScene_h
#define itkCurveFiducialPhantomScene_h

#include "itkCurveFiducialPhantomGenerator.h"

#include <vector>

namespace itk
{
/** The phantom generator's parts (private to the library): the scene it renders, the
 * distractors placed in it, the renderer of its slices and the truth file. */
namespace CurveFiducialPhantomDetail
{
constexpr double Pi = 3.14159265358979323846;

/** Intensities of one modality. */
struct Palette
{
  double air, tissue, plastic, cancellous, cortex, calcification, metal;
};

Palette
PaletteFor(CurveFiducialPhantomGenerator::Modality modality);

/** An ellipsoid (image frame) with an optional inner ellipsoid (a shell). */
struct Ellipsoid
{
  cfr::Vector3 center;
  cfr::Matrix3 axes; // columns: unit axes
  cfr::Vector3 radii;
  double       value = 0;
  double       innerOffset = 0; // > 0: the inner ellipsoid, radii − offset, has innerValue
  double       innerValue = 0;

  // A lower bound on the distance to the surface, signed (negative inside): the scaled
  // function is 1-Lipschitz, so it never overstates how far a boundary is.
  static double
  Signed(const cfr::Vector3 & local, const cfr::Vector3 & radii)
  {
    return (local.cwiseQuotient(radii).norm() - 1.0) * radii.minCoeff();
  }
  double
  BoundingRadius() const
  {
    return radii.maxCoeff();
  }
};

/** A metal piece's streaks: straight bands through it across the slices of its slab. */
struct MetalStreaks
{
  struct Band
  {
    cfr::Vector3 along, across; // unit, in the slice plane
    double       amplitude;     // at 30 mm from the metal; signed (bright or dark)
    double       width;         // σ of the profile across the band
  };
  cfr::Vector3      center;       // image frame
  double            radius = 0;   // of the metal piece
  double            halfSlab = 0; // the bands' slab along the slice normal
  std::vector<Band> bands;        // none in MR

  /** The streaks' value at p, a point of a slice within the slab. */
  double
  At(const cfr::Vector3 & p) const
  {
    const cfr::Vector3 d = p - center;
    double             sum = 0;
    for (const Band & b : bands)
    {
      const double e = d.dot(b.across) / b.width;
      if (std::abs(e) < 5)
      {
        sum += b.amplitude * std::exp(-0.5 * e * e) * 30.0 / (30.0 + std::abs(d.dot(b.along)));
      }
    }
    return sum;
  }
};

/** A capped cylinder or a box in the device frame. */
struct DeviceSolid
{
  enum Kind
  {
    None,
    Cylinder,
    Box
  } kind = None;
  cfr::Vector3 point = cfr::Vector3::Zero(); // cylinder: a point on the axis; box: centre
  cfr::Vector3 axis = cfr::Vector3::UnitZ();
  double       radius = 0, z0 = 0, z1 = 0;  // cylinder
  cfr::Vector3 half = cfr::Vector3::Zero(); // box

  double
  Signed(const cfr::Vector3 & x) const
  {
    if (kind == Cylinder)
    {
      const cfr::Vector3 d = x - point;
      const double       z = d.dot(axis);
      const double       rho = (d - z * axis).norm();
      return std::max(rho - radius, std::max(z0 - z, z - z1));
    }
    const cfr::Vector3 q = (x - point).cwiseAbs() - half;
    const double       outside = q.cwiseMax(0.0).norm();
    return outside > 0 ? outside : q.maxCoeff();
  }
};

struct CurveSample
{
  double       s;
  cfr::Vector3 device;
  cfr::Vector3 image;
};

/** One solid of the scene, in order of precedence (a later one wins where they overlap). */
struct Solid
{
  enum Kind
  {
    Tissue,
    Outer,
    Inner,
    Device
  } kind;
  Ellipsoid    ellipsoid; // Outer, Inner
  double       value;
  cfr::Vector3 center; // of a bounding sphere (Tissue: of the elliptic cylinder)
  double       radius; // of the bounding sphere
};

/** Everything Generate renders, fixed before the first voxel: the grid, the curves sampled,
 * the solids and how voxels are sampled. The steps below fill it in order. */
struct PhantomScene
{
  // The grid.
  cfr::Matrix3 D;
  cfr::Vector3 origin, u, v, n;
  double       sx = 0, sy = 0, sliceSpacing = 0, T = 0, halfDiagonal = 0;
  std::size_t  nx = 0, ny = 0;
  // The fiducials, sampled about a quarter of the smallest voxel dimension apart.
  const cfr::FiducialPattern *          pattern = nullptr;
  cfr::RigidTransform                   deviceFromImage;
  double                                tubeRadius = 0, step = 0, marker = 0;
  std::vector<std::vector<CurveSample>> samples;
  cfr::Vector3                          center;           // the device's, device frame
  double                                deviceRadius = 0; // in-plane-independent bound: 3D radius
  // The solids.
  Palette                   palette;
  cfr::Vector3              centerImage;
  double                    tissueA = 0, tissueB = 0; // the patient's elliptic cylinder
  DeviceSolid               body;
  std::vector<Ellipsoid>    distractors; // drawn in order: bones, calcifications, bubbles, metal
  std::vector<Solid>        solids;
  std::vector<MetalStreaks> streaks;
  bool                      fiducials = true;
  // The voxels: supersampling of boundary voxels, noise.
  unsigned ns = 1, nt = 1;
  double   noise = 0;
  bool     rician = false;
  unsigned seed = 1;
};

/** The whole scene of the generator: its grid, the fiducials sampled, the device's body, the
 * patient and its distractors, the metal streaks, the solids in order of precedence. */
PhantomScene
BuildScene(const CurveFiducialPhantomGenerator & g);

/** The grid and the pattern's constants of the scene (the first step of BuildScene). */
PhantomScene
SceneGrid(const CurveFiducialPhantomGenerator & g);
} // namespace CurveFiducialPhantomDetail
} // namespace itk

#endif
