/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkCurveFiducialPhantomGenerator_h
#define itkCurveFiducialPhantomGenerator_h

#include "cfrFiducialPattern.h"
#include "itkCurveFiducialImageFile.h"

#include "itkObject.h"

#include <array>
#include <string>

namespace itk
{
/** \class CurveFiducialPhantomGenerator
 * \brief Renders a synthetic CT or MR volume of any fiducial pattern at a known pose.
 *
 * The scene, in order of precedence (later wins): background (air), an optional soft-tissue
 * body (an elliptic cylinder along the slice axis around the device) holding bone-like
 * ellipsoids (cortical shell and cancellous core), small bright calcifications and air
 * bubbles as distractors; the device's plastic body (a cylinder of radius r − d/2 when
 * every fiducial lies at one radius r from a common axis, as for the paper's frame; else
 * the box of the fiducials shrunk by d/2; or none); and the fiducial tubes (diameter d
 * from the pattern, capped at the curves' ends).
 *
 * Partial volume: a voxel is its footprint (in-plane spacing × slice thickness, which may
 * differ from the slice spacing) averaged over supersampling points wherever a boundary
 * passes through it; elsewhere it is its centre's value. A tube's boundary is found by the
 * distance to its centre line: for each slice only the curve samples near the slab are
 * kept, and per voxel near them the closest point is found by Newton's method on s from the
 * nearest sample — no search over all voxels × all curve samples.
 *
 * Intensities: CT in HU (air −1000, tissue 40, device plastic 120, cancellous bone 300,
 * cortex 1400 — brighter than the markers, on purpose —, calcifications 1000, markers 1000
 * unless set); MR-like (air 0, tissue 300, plastic 0, marrow 600, cortex 150,
 * calcifications 900, markers 1000). Calcifications are spheres of about the tube's
 * diameter: in a single slice they look exactly like a fiducial, so only the solver can
 * reject them. Noise: Gaussian for CT, Rician (magnitude of complex Gaussian) for MR, of
 * the σ given. Deterministic for a seed (slices are rendered in parallel, each with its
 * own generator).
 *
 * Metal streaks (CT's artefact of dental fillings, pins and posts), independent of the
 * tissue: each source is a small metal piece (3000 HU, 2.5–4 mm radius) in the first third
 * of the slices (index axis 2 from 0: the inferior third of an axial LPS grid), in the middle
 * half of the field in-plane, casting 6–10 straight bands across its slices (a slab 2–6 mm
 * thick), alternately bright and dark, 300–800 HU at 30 mm from the metal and fading as
 * 30 / (30 + r), each a Gaussian profile of σ 0.6–1.5 mm across. Added before the noise. MR
 * has no such streaks: there the piece is a void and casts no bands. They are what makes the lower slices of a head CT
 * in a stereotactic frame hard: where bands cross, or a band crosses a rod, the slice holds bright spots of a
 * fiducial's size. Placed from the seed by their own generator, so turning them on changes nothing else of a phantom.
 *
 * The fiducial tubes can be left out (FiducialsOff): the same scene with the frame's markers
 * removed, the case a registration must answer with "no frame found".
 *
 * The grid: size, spacing, direction (orthonormal; oblique allowed), and origin — by
 * default chosen so that the grid's centre is the device's centre (the centre of the
 * pattern's bounding box) at the pose.
 *
 * Write the volume with WriteDicomSeries or WriteCurveFiducialImage
 * (itkCurveFiducialImageFile.h), the truth with WriteTruth.
 *
 * Its parts, private to the library (src/, namespace CurveFiducialPhantomDetail): the scene
 * (itkCurveFiducialPhantomScene: grid, sampled curves, device body, solids), the distractors
 * (itkCurveFiducialPhantomDistractors: bones, calcifications, air bubbles, metal streaks), the
 * slice renderer (itkCurveFiducialPhantomSliceRenderer: tubes, partial volume, noise) and the
 * truth file (itkCurveFiducialPhantomTruth).
 * \ingroup CurveFiducialRegistration
 */
class CurveFiducialPhantomGenerator : public Object
{
public:
  ITK_DISALLOW_COPY_AND_MOVE(CurveFiducialPhantomGenerator);

  using Self = CurveFiducialPhantomGenerator;
  using Superclass = Object;
  using Pointer = SmartPointer<Self>;
  using ConstPointer = SmartPointer<const Self>;

  itkNewMacro(Self);
  itkTypeMacro(CurveFiducialPhantomGenerator, Object);

  enum class Modality
  {
    CT,
    MR
  };
  enum class DeviceBody
  {
    Automatic, ///< cylinder for a cylindrical pattern, else a box
    None
  };

  void
  SetPattern(const cfr::FiducialPattern & pattern)
  {
    m_Pattern = pattern;
    this->Modified();
  }
  const cfr::FiducialPattern &
  GetPattern() const
  {
    return m_Pattern;
  }
  /** The true pose: x_image = R x_device + b. */
  void
  SetImageFromDevice(const cfr::RigidTransform & imageFromDevice)
  {
    m_ImageFromDevice = imageFromDevice;
    this->Modified();
  }
  const cfr::RigidTransform &
  GetImageFromDevice() const
  {
    return m_ImageFromDevice;
  }
  /** Sets the modality and its default noise (CT 20 HU, MR 5% of the marker intensity). */
  void
  SetModality(Modality modality);
  Modality
  GetModality() const
  {
    return m_Modality;
  }

  void
  SetSize(const std::array<unsigned int, 3> & size)
  {
    m_Size = size;
    this->Modified();
  }
  const std::array<unsigned int, 3> &
  GetSize() const
  {
    return m_Size;
  }
  void
  SetSpacing(const cfr::Vector3 & spacing)
  {
    m_Spacing = spacing;
    this->Modified();
  }
  const cfr::Vector3 &
  GetSpacing() const
  {
    return m_Spacing;
  }
  /** Columns: the directions of index axes 0, 1, 2 in LPS (orthonormalised). */
  void
  SetDirection(const cfr::Matrix3 & direction)
  {
    m_Direction = direction;
    this->Modified();
  }
  const cfr::Matrix3 &
  GetDirection() const
  {
    return m_Direction;
  }
  /** An explicit origin (turns CenterOnDevice off). */
  void
  SetOrigin(const cfr::Vector3 & origin)
  {
    m_Origin = origin;
    m_CenterOnDevice = false;
    this->Modified();
  }
  /** The origin Generate uses (computed when CenterOnDevice is on). */
  cfr::Vector3
  GetOrigin() const;
  itkSetMacro(CenterOnDevice, bool);
  itkGetConstMacro(CenterOnDevice, bool);
  itkBooleanMacro(CenterOnDevice);

  /** mm; 0 (default): the spacing along index axis 2. */
  itkSetMacro(SliceThickness, double);
  itkGetConstMacro(SliceThickness, double);
  /** Supersampling points per in-plane axis of a boundary voxel (through the slab as many
   * as keep the sample distance about the same). */
  itkSetClampMacro(Supersampling, unsigned int, 1, 16);
  itkGetConstMacro(Supersampling, unsigned int);

  void
  SetDeviceBodyKind(DeviceBody kind)
  {
    m_DeviceBodyKind = kind;
    this->Modified();
  }
  DeviceBody
  GetDeviceBodyKind() const
  {
    return m_DeviceBodyKind;
  }
  /** The soft-tissue body and its distractors. */
  itkSetMacro(Tissue, bool);
  itkGetConstMacro(Tissue, bool);
  itkBooleanMacro(Tissue);
  itkSetMacro(NumberOfBones, unsigned int);
  itkGetConstMacro(NumberOfBones, unsigned int);
  itkSetMacro(NumberOfCalcifications, unsigned int);
  itkGetConstMacro(NumberOfCalcifications, unsigned int);
  itkSetMacro(NumberOfAirBubbles, unsigned int);
  itkGetConstMacro(NumberOfAirBubbles, unsigned int);
  /** Metal pieces casting streaks in the first third of the slices (0: none). */
  itkSetMacro(NumberOfStreakSources, unsigned int);
  itkGetConstMacro(NumberOfStreakSources, unsigned int);
  /** Render the fiducial tubes (default on); off leaves the rest of the scene as it is. */
  itkSetMacro(Fiducials, bool);
  itkGetConstMacro(Fiducials, bool);
  itkBooleanMacro(Fiducials);

  /** Marker intensity (HU for CT); the other intensities are fixed per modality. */
  itkSetMacro(MarkerIntensity, double);
  itkGetConstMacro(MarkerIntensity, double);
  itkSetMacro(NoiseSigma, double);
  itkGetConstMacro(NoiseSigma, double);
  itkSetMacro(Seed, unsigned int);
  itkGetConstMacro(Seed, unsigned int);

  /** Render the volume. */
  CurveFiducialImageType::Pointer
  Generate() const;

  /** The truth: a JSON file (pattern, modality, grid, image_from_device and
   * device_from_image as 4×4 matrices) and, if `transformPath` is not empty, an ITK
   * transform file holding image_from_device (= image_from_robot without calibration,
   * the registration filter's output direction). Both atomic. */
  void
  WriteTruth(const std::string & jsonPath, const std::string & transformPath = "") const;

  /** The device's centre in the device frame (centre of the pattern's bounding box). */
  cfr::Vector3
  DeviceCenter() const;

protected:
  CurveFiducialPhantomGenerator() = default;
  ~CurveFiducialPhantomGenerator() override = default;
  void
  PrintSelf(std::ostream & os, Indent indent) const override;

private:
  cfr::FiducialPattern        m_Pattern = cfr::FiducialPattern::Paper();
  cfr::RigidTransform         m_ImageFromDevice;
  Modality                    m_Modality = Modality::CT;
  std::array<unsigned int, 3> m_Size{ { 128, 128, 64 } };
  cfr::Vector3                m_Spacing = cfr::Vector3(0.5, 0.5, 1.0);
  cfr::Matrix3                m_Direction = cfr::Matrix3::Identity();
  cfr::Vector3                m_Origin = cfr::Vector3::Zero();
  bool                        m_CenterOnDevice = true;
  double                      m_SliceThickness = 0.0;
  unsigned int                m_Supersampling = 4;
  DeviceBody                  m_DeviceBodyKind = DeviceBody::Automatic;
  bool                        m_Tissue = false;
  unsigned int                m_NumberOfBones = 3;
  unsigned int                m_NumberOfCalcifications = 2;
  unsigned int                m_NumberOfAirBubbles = 3;
  unsigned int                m_NumberOfStreakSources = 0;
  bool                        m_Fiducials = true;
  double                      m_MarkerIntensity = 1000.0;
  double                      m_NoiseSigma = 20.0;
  unsigned int                m_Seed = 1;
};

} // namespace itk

#endif
