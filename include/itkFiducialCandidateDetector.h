/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkFiducialCandidateDetector_h
#define itkFiducialCandidateDetector_h

#include "itkFiducialCandidateSource.h"

#include <memory>
#include <type_traits>

namespace itk
{
namespace CurveFiducialDetail
{
struct DetectionLimits;
template <typename TPixel>
struct SliceWorkspace;
template <typename TPixel>
struct SliceSession;
} // namespace CurveFiducialDetail

/** \class FiducialCandidateDetector
 * \brief Finds the fiducial cross-sections of a 3D image slice by slice (index axis 2) and
 * outputs them, with each slice's plane, as a FiducialCandidateSet.
 *
 * Per slice, independently and in parallel (MultiThreaderBase::ParallelizeArray, each thread
 * reusing its own buffers), on the slice in its own pixel type when that is an integer of at
 * most 16 bits (the stored short or unsigned short of a DICOM series: read in place, no
 * copy), else converted to float; the values, and so the candidates, are the same either way:
 * 1. **Background removal: a white top-hat** (itkFiducialTopHat.h). The slice minus its grey-scale opening by a
 *    square of side W = 1.75 d + one pixel (d: tube diameter). A tube's cross-section is never
 *    wide enough to hold that square (its narrowest width is d even when cut obliquely), so
 *    it survives whole, standing on a zero background; everything wider — the patient's
 *    body, the device's body, bone, slow MR shading — is removed. Dark things (air) vanish.
 *    Erosion and dilation are separable van Herk/Gil–Werman running min/max filters:
 *    O(1) per pixel whatever W; across rows they run over whole rows at once.
 * 2. **Automatic threshold, no tuning across CT and MR.** The top-hat's own noise level is
 *    estimated robustly (median + 1.4826·MAD of the top-hat over the pixels that are not
 *    exactly zero, so a masked-out region does not count), both found exactly by a radix
 *    selection (cfrRankSelection.h), no sort. Pixels above median + 4σ (and
 *    above 2% of the slice's largest top-hat value, which matters only for noiseless
 *    images) form connected components (8-connected); a component needs a peak above
 *    median + 8σ (and 5% of the slice's largest top-hat value). Each component is then split
 *    at half of its own peak — a local half-maximum, so unevenly bright markers (MR coils)
 *    are each cut at their own level. Absolute intensity never enters, which is why one
 *    method serves CT in HU and MR in arbitrary units.
 * 3. **Size and shape limits** from the tube diameter d, the pixel spacing, the slice
 *    thickness T and the largest tilt θ of a tube to the slice normal
 *    (SetMaximumTilt, default 60°). A tube cut obliquely shows an ellipse of area
 *    π d²/(4 cos θ), smeared by T tan θ across a thick slice, so the area must lie in
 *    [0.25 π d²/4, 1.5 (π d²/(4 cos θ) + d T tan θ) + π d s] (s: the larger pixel spacing),
 *    the narrow width (4√λ_min of the second moments) in [0.4 d, 1.75 d + 2 s], and the
 *    roundness (√(λ_min/λ_max)) at least 1/(1/cos θ + T tan θ / d + 1). Last, a blob
 *    whose peak contrast is below 30% of the brightest tube-shaped blob's in the slice is
 *    dropped (partial-volume ends, noise, small vessels).
 * 4. **Sub-voxel centroid**: over the half-maximum region grown by two pixels (so the
 *    partial-volume rim counts), each pixel weighs the fraction of it the tube fills,
 *    f = (I − B)/(M − B) clamped to [0, 1], with B the local background — the opening plus
 *    the top-hat's median, since in noise an opening lies below the local mean — and M the
 *    blob's brightest pixel. Interior pixels weigh 1 whatever lies behind the tube
 *    (plastic on one side, air or tissue on the other), which the top-hat itself would not
 *    give: it would pull the centroid toward the darker side. The centroid is mapped to
 *    physical LPS coordinates through the image's origin, spacing and direction; the area
 *    is Σ f times the pixel area.
 *
 * Why the 2D centroid of a thick slice is the right point: the slab of a straight tube of
 * circular section between the slice's two faces is symmetric under the point reflection
 * through the crossing of the tube's centre line with the slice's mid-plane, and so is its
 * partial-volume intensity; the centroid of a centrally symmetric distribution is its
 * centre. For a curved fiducial (a helix) this holds up to the curvature over the slab,
 * negligible for slabs of a few mm on the paper's helices.
 *
 * Optional: a mask image (non-zero = keep; any grid, looked up by physical point) and a
 * physical region of interest (a box in LPS, of any orientation); a candidate is kept if its
 * centroid lies in both. The region of interest also bounds the work: only the slices it
 * reaches are searched, and in them only its bounding rectangle grown by a margin (twice the
 * top-hat's square, a tube section's largest extent, two pixels) that keeps each kept blob's
 * pixels and top-hat as on the whole slice; the noise level is then that rectangle's.
 *
 * A blob within two pixels of the slice's border is dropped (its centroid would be pulled
 * inward).
 *
 * Limits: slices are the image's index-axis-2 slices (for a volume acquired in another
 * orientation, the fiducials must still cross those slices); two tubes that touch in a
 * slice merge and are rejected there; a tube lying almost in the slice plane is rejected
 * by the shape limits.
 *
 * The default FiducialCandidateSource of CurveFiducialImageRegistrationFilter; the settings and
 * the slice-by-slice contract (BeginSlices, AddSlice from any thread, EndSlices) are the
 * interface's. Its steps: the top-hat (itkFiducialTopHat.h), the limits and the searched part
 * (itkFiducialDetectionLimits.h), the signal field (itkFiducialSignalField.h), the noise and
 * the blobs (itkFiducialBlobFinding.h, itkFiducialSparseLabels.h), their measures
 * (itkFiducialBlobMeasures.h), each thread's buffers (itkFiducialSliceWorkspace.h).
 * \ingroup CurveFiducialRegistration
 */
template <typename TInputImage>
class ITK_TEMPLATE_EXPORT FiducialCandidateDetector : public FiducialCandidateSource<TInputImage>
{
public:
  ITK_DISALLOW_COPY_AND_MOVE(FiducialCandidateDetector);

  using Self = FiducialCandidateDetector;
  using Superclass = FiducialCandidateSource<TInputImage>;
  using Pointer = SmartPointer<Self>;
  using ConstPointer = SmartPointer<const Self>;

  itkNewMacro(Self);
  itkTypeMacro(FiducialCandidateDetector, FiducialCandidateSource);

  static_assert(std::is_arithmetic<typename TInputImage::PixelType>::value,
                "FiducialCandidateDetector works on scalar images (integer or floating-point pixels)");

  using InputImageType = TInputImage;
  using InputPixelType = typename TInputImage::PixelType;
  /** The type a slice is searched in: the stored integer type up to 16 bits (its differences
   * are exact in float, so every value is the float search's), else float. */
  using WorkPixelType =
    std::conditional_t<std::is_integral<InputPixelType>::value && sizeof(InputPixelType) <= 2, InputPixelType, float>;
  using MaskImageType = typename Superclass::MaskImageType;
  using OutputType = typename Superclass::OutputType;

  /** FiducialCandidateSource's streaming contract; Update() runs this same code. */
  void
  BeginSlices() override;
  void
  AddSlice(IndexValueType k, const InputPixelType * pixels) override;
  FiducialCandidateSet::Pointer
  EndSlices() override;

protected:
  FiducialCandidateDetector() = default;
  ~FiducialCandidateDetector() override = default;
  void
  PrintSelf(std::ostream & os, Indent indent) const override;

private:
  using Limits = CurveFiducialDetail::DetectionLimits;
  using Workspace = CurveFiducialDetail::SliceWorkspace<WorkPixelType>;
  using Session = CurveFiducialDetail::SliceSession<WorkPixelType>;

  /** Detect in slice k (`pixels`: its whole rows) with a workspace no other thread uses
   * meanwhile; thread-safe. */
  FiducialCandidateSlice
  DetectSlice(IndexValueType k, const InputPixelType * pixels, const Limits & limits, Workspace & workspace) const;
  /** The searched rectangle of a slice in the work type: the slice's own pixels when the
   * types agree and whole rows are searched, else copied (and converted) into the workspace. */
  const WorkPixelType *
  LoadSlice(const InputPixelType * pixels, const Limits & limits, Workspace & workspace) const;
  /** The part of a loaded slice where a crossing could show (out.fieldMin/Max): its signal, a
   * tube's radius in from the border, within the region of interest's shadow on the slice. */
  void
  RecordField(const WorkPixelType * slice, const Limits & limits, FiducialCandidateSlice & out) const;
  /** The tube-shaped blobs of slice k (labelled in workspace.blobs) as candidates, with each
   * one's peak top-hat contrast in `peaks`. */
  void
  MeasureBlobs(IndexValueType k, const WorkPixelType * slice, int blobs, double noiseMedian, const Limits & limits,
               Workspace & workspace, FiducialCandidateSlice & out, std::vector<double> & peaks) const;
  /** The physical point (LPS) of slice k at (cx, cy) mm from the searched rectangle's first pixel. */
  cfr::Vector3
  PhysicalPosition(IndexValueType k, double cx, double cy, const Limits & limits) const;

  std::unique_ptr<Session> m_Session; // between BeginSlices and EndSlices
};

} // namespace itk

#ifndef ITK_MANUAL_INSTANTIATION
#  include "itkFiducialCandidateDetector.hxx"
#endif

#endif
