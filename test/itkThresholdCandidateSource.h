/*=========================================================================
 *  CurveFiducialRegistration — a second detector, for the tests: a fixed threshold and the
 *  centroids of what lies above it. All a new detector takes is this one file: the interface's
 *  three streaming steps (reading the pixels, from any thread) and PrintSelf; it reuses the
 *  detector's sparse labelling step. Its object factory makes it the composite registration
 *  filter's default source, with no other change.
 *=========================================================================*/
#ifndef itkThresholdCandidateSource_h
#define itkThresholdCandidateSource_h

#include "itkFiducialCandidateSource.h"
#include "itkFiducialSparseLabels.h"
#include "itkSlicePlane.h"

#include "itkCreateObjectFunction.h"
#include "itkObjectFactoryBase.h"
#include "itkVersion.h"

#include <cmath>
#include <vector>

namespace itk
{
namespace testing
{
/** \class ThresholdCandidateSource
 * \brief A FiducialCandidateSource for noiseless images: in each slice the 8-connected
 * components of the pixels above SetThreshold, each one's centroid weighted by its intensity
 * above the threshold, kept if its area is within [0.25, 3] times a tube section's.
 * \ingroup CurveFiducialRegistration
 */
template <typename TInputImage>
class ThresholdCandidateSource : public FiducialCandidateSource<TInputImage>
{
public:
  ITK_DISALLOW_COPY_AND_MOVE(ThresholdCandidateSource);

  using Self = ThresholdCandidateSource;
  using Superclass = FiducialCandidateSource<TInputImage>;
  using Pointer = SmartPointer<Self>;
  using InputImageType = typename Superclass::InputImageType;
  using InputPixelType = typename Superclass::InputPixelType;

  itkNewMacro(Self);
  itkTypeMacro(ThresholdCandidateSource, FiducialCandidateSource);

  itkSetMacro(Threshold, double);
  itkGetConstMacro(Threshold, double);

  void
  BeginSlices() override
  {
    if (!this->GetInput() || !(this->GetTubeDiameter() > 0))
    {
      itkExceptionMacro("SetInput and SetTubeDiameter (or SetPattern) before BeginSlices");
    }
    const auto region = this->GetInput()->GetBufferedRegion();
    m_KStart = region.GetIndex()[2];
    m_Slices.assign(region.GetSize()[2], FiducialCandidateSlice());
  }

  void
  AddSlice(IndexValueType k, const InputPixelType * pixels) override
  {
    const InputImageType * image = this->GetInput();
    const auto             region = image->GetBufferedRegion();
    const std::size_t      nx = region.GetSize()[0], ny = region.GetSize()[1];
    const double           sx = image->GetSpacing()[0], sy = image->GetSpacing()[1], r = 0.5 * this->GetTubeDiameter();
    FiducialCandidateSlice & out = m_Slices.at(std::size_t(k - m_KStart)); // this call's own slot
    out.sliceIndex = int(k);
    out.plane = SlicePlane(image, k);
    out.fieldMin = cfr::Vector2(region.GetIndex()[0] * sx + r, region.GetIndex()[1] * sy + r);
    out.fieldMax = out.fieldMin + cfr::Vector2((nx - 1) * sx - 2 * r, (ny - 1) * sy - 2 * r);
    std::vector<std::size_t> above;
    for (std::size_t i = 0; i < nx * ny; ++i)
    {
      if (pixels[i] > m_Threshold)
      {
        above.push_back(i);
      }
    }
    CurveFiducialDetail::SparseLabels labels; // one per call: calls from any thread share nothing
    const int                         n = labels.Label(above.data(), above.size(), nx, ny);
    std::vector<double>               w(n + 1, 0.0), x(n + 1, 0.0), y(n + 1, 0.0), count(n + 1, 0.0);
    for (std::size_t i : labels.Pixels())
    {
      const double weight = double(pixels[i]) - m_Threshold;
      w[labels[i]] += weight;
      x[labels[i]] += weight * double(i % nx);
      y[labels[i]] += weight * double(i / nx);
      count[labels[i]] += 1;
    }
    const double section = M_PI * r * r, pixelArea = sx * sy;
    for (int b = 1; b <= n; ++b)
    {
      FiducialCandidate c;
      c.area = count[b] * pixelArea;
      if (c.area < 0.25 * section || c.area > 3 * section)
      {
        continue;
      }
      ContinuousIndex<double, 3> ci;
      ci[0] = region.GetIndex()[0] + x[b] / w[b];
      ci[1] = region.GetIndex()[1] + y[b] / w[b];
      ci[2] = double(k);
      typename InputImageType::PointType p;
      image->TransformContinuousIndexToPhysicalPoint(ci, p);
      c.position = cfr::Vector3(p[0], p[1], p[2]);
      c.meanIntensity = m_Threshold + w[b] / count[b];
      if (this->InsideRegionAndMask(c.position))
      {
        out.candidates.push_back(c);
      }
    }
  }

  FiducialCandidateSet::Pointer
  EndSlices() override
  {
    auto set = FiducialCandidateSet::New();
    set->SetSlices(std::move(m_Slices));
    m_Slices.clear();
    return set;
  }

protected:
  ThresholdCandidateSource() = default;
  ~ThresholdCandidateSource() override = default;

  void
  PrintSelf(std::ostream & os, Indent indent) const override
  {
    Superclass::PrintSelf(os, indent);
    os << indent << "Threshold: " << m_Threshold << std::endl;
  }

private:
  double                              m_Threshold = 0.0;
  std::vector<FiducialCandidateSlice> m_Slices; // between BeginSlices and EndSlices
  IndexValueType                      m_KStart = 0;
};

/** \class ThresholdCandidateSourceFactory
 * \brief Makes ThresholdCandidateSource the default FiducialCandidateSource of every
 * CurveFiducialImageRegistrationFilter made while it is registered
 * (itk::ObjectFactoryBase::RegisterFactory).
 * \ingroup CurveFiducialRegistration
 */
template <typename TInputImage>
class ThresholdCandidateSourceFactory : public ObjectFactoryBase
{
public:
  ITK_DISALLOW_COPY_AND_MOVE(ThresholdCandidateSourceFactory);

  using Self = ThresholdCandidateSourceFactory;
  using Pointer = SmartPointer<Self>;

  itkFactorylessNewMacro(Self);
  itkTypeMacro(ThresholdCandidateSourceFactory, ObjectFactoryBase);

  const char *
  GetITKSourceVersion() const override
  {
    return ITK_SOURCE_VERSION;
  }
  const char *
  GetDescription() const override
  {
    return "ThresholdCandidateSource as the default FiducialCandidateSource";
  }

protected:
  ThresholdCandidateSourceFactory()
  {
    this->RegisterOverride(typeid(FiducialCandidateSource<TInputImage>).name(),
                           typeid(ThresholdCandidateSource<TInputImage>).name(),
                           "threshold candidates",
                           true,
                           CreateObjectFunction<ThresholdCandidateSource<TInputImage>>::New());
  }
  ~ThresholdCandidateSourceFactory() override = default;
};
} // namespace testing
} // namespace itk

#endif
