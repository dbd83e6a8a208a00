/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "itkCurveFiducialPhantomSliceRenderer.h"

#include <cmath>
#include <random>

namespace itk
{
namespace CurveFiducialPhantomDetail
{
namespace
{
/** Closest parameter on a curve to p (device frame) by Newton on (x(s) − p)·x'(s) = 0. */
double
ClosestParameter(const cfr::FiducialCurve & c, const cfr::Vector3 & p, double s, int iterations)
{
  for (int it = 0; it < iterations; ++it)
  {
    const cfr::Vector3 r = c.Position(s) - p;
    const cfr::Vector3 t = c.Tangent(s);
    double             fp = t.squaredNorm() + r.dot(c.SecondDerivative(s));
    if (!(fp > 0))
    {
      fp = t.squaredNorm();
    }
    const double next = std::min(c.GetS1(), std::max(c.GetS0(), s - r.dot(t) / fp));
    const bool   done = std::abs(next - s) * std::sqrt(t.squaredNorm()) < 1e-7;
    s = next;
    if (done)
    {
      break;
    }
  }
  return s;
}

/** A lower bound on the distance to the solid's surface, signed (negative inside). */
double
SignedDistance(const PhantomScene & s, const Solid & solid, const cfr::Vector3 & p)
{
  switch (solid.kind)
  {
    case Solid::Tissue: {
      const cfr::Vector3 d = p - s.centerImage;
      // An elliptic cylinder: no bound along n.
      return Ellipsoid::Signed(cfr::Vector3(d.dot(s.u), d.dot(s.v), 0), cfr::Vector3(s.tissueA, s.tissueB, 1e30));
    }
    case Solid::Outer:
      return Ellipsoid::Signed(solid.ellipsoid.axes.transpose() * (p - solid.center), solid.ellipsoid.radii);
    case Solid::Inner:
      return Ellipsoid::Signed(solid.ellipsoid.axes.transpose() * (p - solid.center),
                               solid.ellipsoid.radii.array() - solid.ellipsoid.innerOffset);
    case Solid::Device:
      break;
  }
  return s.body.Signed(s.deviceFromImage(p));
}

/** Renders one slice k of the scene: per voxel the tubes first (inside, outside or through
 * it), then the other solids at its centre, and where a boundary passes through the voxel the
 * average over its supersampling points; then the noise. */
class SliceRenderer
{
public:
  SliceRenderer(const PhantomScene & s, SizeValueType k)
    : m_Scene(s)
    , m_SliceOrigin(s.origin + double(k) * s.sliceSpacing * s.n)
    , m_NoiseRng(std::uint64_t(s.seed) * 1000003ULL + k)
  {
    this->FindActiveSolids();
    if (s.fiducials)
    {
      this->FindNearbyTubes();
    }
    for (const MetalStreaks & m : s.streaks)
    {
      if (std::abs((m_SliceOrigin - m.center).dot(s.n)) <= m.halfSlab)
      {
        m_Streaks.push_back(&m);
      }
    }
  }

  void
  Render(float * out)
  {
    const PhantomScene & s = m_Scene;
    for (std::size_t y = 0; y < s.ny; ++y)
    {
      for (std::size_t x = 0; x < s.nx; ++x)
      {
        const cfr::Vector3 c = m_SliceOrigin + double(x) * s.sx * s.u + double(y) * s.sy * s.v;
        double             value = this->VoxelValue(x, y, c);
        for (const MetalStreaks * m : m_Streaks)
        {
          value += m->At(c);
        }
        out[y * s.nx + x] = static_cast<float>(this->AddNoise(value));
      }
    }
  }

private:
  /** A pixel rectangle outside which a solid is certainly absent (and has no boundary within a voxel). */
  struct Window
  {
    const Solid * solid;
    long          x0, x1, y0, y1;
  };
  /** A tube's samples near this slab and the pixel rectangle they can reach. */
  struct TubeWindow
  {
    std::size_t              fiducial;
    std::vector<CurveSample> near;
    long                     x0, x1, y0, y1;
  };
  struct Near
  {
    const Solid * solid;
    bool          inside;
    bool          uncertain; // a boundary within the voxel
  };

  void
  FindActiveSolids()
  {
    const PhantomScene & s = m_Scene;
    const double         reach = 0.5 * s.T + s.halfDiagonal;
    for (const Solid & solid : s.solids)
    {
      const cfr::Vector3 d = solid.center - m_SliceOrigin;
      double             ru, rv;
      if (solid.kind == Solid::Tissue)
      {
        ru = s.tissueA + s.halfDiagonal;
        rv = s.tissueB + s.halfDiagonal;
      }
      else
      {
        if (std::abs(d.dot(s.n)) > solid.radius + reach)
        {
          continue;
        }
        ru = rv = solid.radius + s.halfDiagonal;
      }
      Window w{ &solid,
                long(std::floor((d.dot(s.u) - ru) / s.sx)),
                long(std::ceil((d.dot(s.u) + ru) / s.sx)),
                long(std::floor((d.dot(s.v) - rv) / s.sy)),
                long(std::ceil((d.dot(s.v) + rv) / s.sy)) };
      if (w.x1 >= 0 && w.y1 >= 0 && w.x0 < long(s.nx) && w.y0 < long(s.ny))
      {
        m_Active.push_back(w);
      }
    }
  }

  void
  FindNearbyTubes()
  {
    const PhantomScene & s = m_Scene;
    for (std::size_t f = 0; f < s.samples.size(); ++f)
    {
      TubeWindow w{ f, {}, 0, -1, 0, -1 };
      double     lx = 1e300, hx = -1e300, ly = 1e300, hy = -1e300;
      for (const CurveSample & cs : s.samples[f])
      {
        const cfr::Vector3 d = cs.image - m_SliceOrigin;
        if (std::abs(d.dot(s.n)) <= 0.5 * s.T + s.tubeRadius + s.halfDiagonal + s.step)
        {
          w.near.push_back(cs);
          lx = std::min(lx, d.dot(s.u));
          hx = std::max(hx, d.dot(s.u));
          ly = std::min(ly, d.dot(s.v));
          hy = std::max(hy, d.dot(s.v));
        }
      }
      if (w.near.empty())
      {
        continue;
      }
      const double m = s.tubeRadius + s.halfDiagonal + s.step;
      w.x0 = std::max(0L, long(std::floor((lx - m) / s.sx)));
      w.x1 = std::min(long(s.nx) - 1, long(std::ceil((hx + m) / s.sx)));
      w.y0 = std::max(0L, long(std::floor((ly - m) / s.sy)));
      w.y1 = std::min(long(s.ny) - 1, long(std::ceil((hy + m) / s.sy)));
      if (w.x0 <= w.x1 && w.y0 <= w.y1)
      {
        m_Tubes.push_back(std::move(w));
      }
    }
  }

  /** True if the voxel lies wholly inside a tube; else the tubes through it go to m_Partial. */
  bool
  InsideATube(std::size_t x, std::size_t y, const cfr::Vector3 & c)
  {
    const PhantomScene & s = m_Scene;
    m_Partial.clear();
    for (const TubeWindow & w : m_Tubes)
    {
      if (long(x) < w.x0 || long(x) > w.x1 || long(y) < w.y0 || long(y) > w.y1)
      {
        continue;
      }
      const cfr::FiducialCurve & curve = s.pattern->Curve(w.fiducial);
      const cfr::Vector3         q = s.deviceFromImage(c);
      const CurveSample *        best = &w.near.front();
      double                     bestDistance = 1e300;
      for (const CurveSample & cs : w.near)
      {
        const double dd = (cs.device - q).squaredNorm();
        if (dd < bestDistance)
        {
          bestDistance = dd;
          best = &cs;
        }
      }
      const double t = ClosestParameter(curve, q, best->s, 6);
      const double distance = (curve.Position(t) - q).norm();
      if (distance + s.halfDiagonal < s.tubeRadius)
      {
        return true;
      }
      if (distance - s.halfDiagonal < s.tubeRadius)
      {
        m_Partial.emplace_back(w.fiducial, t);
      }
    }
    return false;
  }

  /** The solids whose window holds the voxel, into m_Near; the value at its centre, and
   * whether a boundary passes through it. */
  double
  CentreValue(std::size_t x, std::size_t y, const cfr::Vector3 & c, bool & uncertain)
  {
    m_Near.clear();
    uncertain = false;
    double centre = m_Scene.palette.air;
    for (const Window & w : m_Active)
    {
      if (long(x) >= w.x0 && long(x) <= w.x1 && long(y) >= w.y0 && long(y) <= w.y1)
      {
        const double sd = SignedDistance(m_Scene, *w.solid, c);
        m_Near.push_back({ w.solid, sd < 0, std::abs(sd) <= m_Scene.halfDiagonal });
        uncertain = uncertain || m_Near.back().uncertain;
        if (sd < 0)
        {
          centre = w.solid->value;
        }
      }
    }
    return centre;
  }

  /** The scene without tubes at a point: the last solid holding it, else air. */
  double
  SceneValue(const cfr::Vector3 & p) const
  {
    for (auto it = m_Near.rbegin(); it != m_Near.rend(); ++it)
    {
      if (it->uncertain ? SignedDistance(m_Scene, *it->solid, p) < 0 : it->inside)
      {
        return it->solid->value;
      }
    }
    return m_Scene.palette.air;
  }

  /** The voxel's footprint averaged over ns × ns × nt points: marker inside a tube, else the scene. */
  double
  Supersampled(const cfr::Vector3 & c) const
  {
    const PhantomScene & s = m_Scene;
    double               sum = 0;
    for (unsigned a = 0; a < s.ns; ++a)
    {
      for (unsigned b = 0; b < s.ns; ++b)
      {
        for (unsigned t = 0; t < s.nt; ++t)
        {
          const cfr::Vector3 p = c + ((a + 0.5) / s.ns - 0.5) * s.sx * s.u + ((b + 0.5) / s.ns - 0.5) * s.sy * s.v +
                                 ((t + 0.5) / s.nt - 0.5) * s.T * s.n;
          bool inTube = false;
          if (!m_Partial.empty())
          {
            const cfr::Vector3 q = s.deviceFromImage(p);
            for (const auto & [f, s0] : m_Partial)
            {
              const cfr::FiducialCurve & curve = s.pattern->Curve(f);
              const double               st = ClosestParameter(curve, q, s0, 3);
              if ((curve.Position(st) - q).squaredNorm() < s.tubeRadius * s.tubeRadius)
              {
                inTube = true;
                break;
              }
            }
          }
          sum += inTube ? s.marker : SceneValue(p);
        }
      }
    }
    return sum / (s.ns * s.ns * s.nt);
  }

  double
  VoxelValue(std::size_t x, std::size_t y, const cfr::Vector3 & c)
  {
    if (this->InsideATube(x, y, c))
    {
      return m_Scene.marker;
    }
    bool         uncertain = false;
    const double centre = this->CentreValue(x, y, c, uncertain);
    return m_Partial.empty() && !uncertain ? centre : this->Supersampled(c);
  }

  /** Gaussian noise for CT; Rician (the magnitude of complex Gaussian noise) for MR. */
  double
  AddNoise(double value)
  {
    const double noise = m_Scene.noise;
    if (!(noise > 0))
    {
      return value;
    }
    const double n1 = noise * m_Gauss(m_NoiseRng);
    if (m_Scene.rician)
    {
      const double n2 = noise * m_Gauss(m_NoiseRng);
      return std::sqrt((value + n1) * (value + n1) + n2 * n2);
    }
    return value + n1;
  }

  const PhantomScene &                        m_Scene;
  const cfr::Vector3                          m_SliceOrigin;
  std::vector<Window>                         m_Active;
  std::vector<TubeWindow>                     m_Tubes;
  std::vector<const MetalStreaks *>           m_Streaks; // whose slab holds this slice
  std::vector<Near>                           m_Near;
  std::vector<std::pair<std::size_t, double>> m_Partial; // (fiducial, s) of tubes through the voxel
  std::mt19937_64                             m_NoiseRng;
  std::normal_distribution<double>            m_Gauss{ 0.0, 1.0 };
};

} // namespace

void
RenderSlice(const PhantomScene & s, SizeValueType k, float * out)
{
  SliceRenderer(s, k).Render(out);
}
} // namespace CurveFiducialPhantomDetail
} // namespace itk
