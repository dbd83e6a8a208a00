/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkFiducialCandidateSet_h
#define itkFiducialCandidateSet_h

#include "cfrGeometry.h"

#include "itkDataObject.h"
#include "itkObjectFactory.h"

#include <vector>

namespace itk
{
/** \class FiducialCandidate
 * \brief One bright blob in a slice that may be a fiducial's cross-section.
 * \ingroup CurveFiducialRegistration
 */
struct FiducialCandidate
{
  cfr::Vector3 position = cfr::Vector3::Zero(); ///< intensity-weighted centroid, image LPS (mm)
  double       area = 0.0;                      ///< mm²: Σ of the pixels' tube fractions times the pixel area
  double       meanIntensity = 0.0;             ///< mean input intensity over the blob's pixels
  double       roundness = 0.0;                 ///< minor / major axis of its second moments: 1 for a circle
  double       weight = 1.0;                    ///< the solvers' weight of the point (measured points may give one)
  int          label = -1;                      ///< the pattern fiducial it is known to belong to; -1: unknown
};

/** \class FiducialCandidateSlice
 * \brief The candidates of one slice and the slice's plane.
 * \ingroup CurveFiducialRegistration
 */
struct FiducialCandidateSlice
{
  int                            sliceIndex = 0; ///< index along the image's third axis
  cfr::ImagePlane                plane;          ///< the slice's mid-plane, image LPS
  std::vector<FiducialCandidate> candidates;
  /** The part of the plane where a crossing could be found (plane coordinates, mm; see
   * cfr::SliceObservation): unbounded unless the detector set it; empty for a slice with no signal. */
  cfr::Vector2 fieldMin = cfr::Vector2::Constant(-std::numeric_limits<double>::infinity());
  cfr::Vector2 fieldMax = cfr::Vector2::Constant(std::numeric_limits<double>::infinity());
};

/** \class FiducialCandidateSet
 * \brief The output of FiducialCandidateDetector: per slice, the plane and its candidates.
 * The input of CurveFiducialRegistrationFilter. Points measured elsewhere (a points file)
 * enter the same filter through SetObservations.
 * \ingroup CurveFiducialRegistration
 */
class FiducialCandidateSet : public DataObject
{
public:
  ITK_DISALLOW_COPY_AND_MOVE(FiducialCandidateSet);

  using Self = FiducialCandidateSet;
  using Superclass = DataObject;
  using Pointer = SmartPointer<Self>;
  using ConstPointer = SmartPointer<const Self>;

  itkNewMacro(Self);
  itkTypeMacro(FiducialCandidateSet, DataObject);

  using SliceContainer = std::vector<FiducialCandidateSlice>;

  const SliceContainer &
  GetSlices() const
  {
    return m_Slices;
  }
  SliceContainer &
  GetSlices()
  {
    return m_Slices;
  }
  void
  SetSlices(SliceContainer slices);

  /** The total number of candidates over all slices. */
  std::size_t
  GetNumberOfCandidates() const;

  /** What the solvers take: every slice (also those without candidates, so slice indices
   * match), every candidate with its weight, area and label (detected ones: weight 1,
   * unlabelled). */
  std::vector<cfr::SliceObservation>
  ToObservations() const;

  /** The slices of measured points (positions, weights, areas, labels; slice k gets index k):
   * the inverse of ToObservations. */
  void
  SetObservations(const std::vector<cfr::SliceObservation> & observations);

  void
  Initialize() override;
  void
  Graft(const DataObject * data) override;

protected:
  FiducialCandidateSet() = default;
  ~FiducialCandidateSet() override = default;
  void
  PrintSelf(std::ostream & os, Indent indent) const override;

private:
  SliceContainer m_Slices;
};

} // namespace itk

#endif
