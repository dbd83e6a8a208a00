/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "itkCurveFiducialPhantomGenerator.h"

#include "itkCurveFiducialPhantomScene.h"
#include "itkCurveFiducialPhantomSliceRenderer.h"
#include "itkCurveFiducialPhantomTruth.h"

#include "itkMetaDataObject.h"
#include "itkMultiThreaderBase.h"

#include <sstream>

namespace itk
{
namespace
{
using CurveFiducialPhantomDetail::PhantomScene;

[[noreturn]] void
Fail(const std::string & message)
{
  throw ExceptionObject(__FILE__, __LINE__, message, "CurveFiducialPhantomGenerator");
}

/** The empty volume on the generator's grid, with its slice thickness in the dictionary. */
CurveFiducialImageType::Pointer
AllocatePhantomImage(const CurveFiducialPhantomGenerator & g, const PhantomScene & s)
{
  auto                                  image = CurveFiducialImageType::New();
  CurveFiducialImageType::RegionType    region;
  CurveFiducialImageType::SizeType      size;
  CurveFiducialImageType::PointType     o;
  CurveFiducialImageType::SpacingType   spacing;
  CurveFiducialImageType::DirectionType direction;
  for (unsigned i = 0; i < 3; ++i)
  {
    size[i] = g.GetSize()[i];
    o[i] = s.origin[i];
    spacing[i] = g.GetSpacing()[i];
    for (unsigned j = 0; j < 3; ++j)
    {
      direction[i][j] = s.D(i, j);
    }
  }
  region.SetSize(size);
  image->SetRegions(region);
  image->SetOrigin(o);
  image->SetSpacing(spacing);
  image->SetDirection(direction);
  image->Allocate();
  std::ostringstream thickness;
  thickness << s.T;
  EncapsulateMetaData<std::string>(image->GetMetaDataDictionary(), "0018|0050", thickness.str());
  return image;
}
} // namespace

void
CurveFiducialPhantomGenerator::SetModality(Modality modality)
{
  m_Modality = modality;
  m_NoiseSigma = modality == Modality::CT ? 20.0 : 0.05 * m_MarkerIntensity;
  this->Modified();
}

cfr::Vector3
CurveFiducialPhantomGenerator::DeviceCenter() const
{
  cfr::Vector3 lo = cfr::Vector3::Constant(1e300), hi = -lo;
  for (std::size_t f = 0; f < m_Pattern.size(); ++f)
  {
    const cfr::FiducialCurve & c = m_Pattern.Curve(f);
    for (int i = 0; i <= 64; ++i)
    {
      const cfr::Vector3 x = c.Position(c.GetS0() + (c.GetS1() - c.GetS0()) * i / 64.0);
      lo = lo.cwiseMin(x);
      hi = hi.cwiseMax(x);
    }
  }
  return 0.5 * (lo + hi);
}

cfr::Vector3
CurveFiducialPhantomGenerator::GetOrigin() const
{
  if (!m_CenterOnDevice)
  {
    return m_Origin;
  }
  const cfr::Matrix3 D = cfr::NearestRotation(m_Direction);
  cfr::Vector3       halfExtent;
  for (int d = 0; d < 3; ++d)
  {
    halfExtent[d] = 0.5 * (m_Size[d] - 1) * m_Spacing[d];
  }
  return m_ImageFromDevice(DeviceCenter()) - D * halfExtent;
}

CurveFiducialImageType::Pointer
CurveFiducialPhantomGenerator::Generate() const
{
  m_Pattern.Validate("phantom pattern \"" + m_Pattern.GetName() + "\"");
  for (int d = 0; d < 3; ++d)
  {
    if (m_Size[d] == 0 || !(m_Spacing[d] > 0))
    {
      Fail("the phantom's size and spacing must be positive in every dimension");
    }
  }
  const PhantomScene scene = CurveFiducialPhantomDetail::BuildScene(*this);
  auto               image = AllocatePhantomImage(*this, scene);
  float *            buffer = image->GetBufferPointer();
  auto               threader = MultiThreaderBase::New();
  threader->ParallelizeArray(
    0,
    m_Size[2],
    [&](SizeValueType k) { CurveFiducialPhantomDetail::RenderSlice(scene, k, buffer + k * scene.nx * scene.ny); },
    nullptr);
  return image;
}

void
CurveFiducialPhantomGenerator::WriteTruth(const std::string & jsonPath, const std::string & transformPath) const
{
  CurveFiducialPhantomDetail::WritePhantomTruth(*this, jsonPath, transformPath);
}

void
CurveFiducialPhantomGenerator::PrintSelf(std::ostream & os, Indent indent) const
{
  Superclass::PrintSelf(os, indent);
  os << indent << "Pattern: " << m_Pattern.GetName() << std::endl;
  os << indent << "ImageFromDevice:\n" << m_ImageFromDevice.Matrix() << std::endl;
  os << indent << "Modality: " << (m_Modality == Modality::CT ? "CT" : "MR") << std::endl;
  os << indent << "Size: " << m_Size[0] << " " << m_Size[1] << " " << m_Size[2] << std::endl;
  os << indent << "Spacing: " << m_Spacing.transpose() << std::endl;
  os << indent << "Direction:\n" << m_Direction << std::endl;
  os << indent << "Origin: " << m_Origin.transpose() << std::endl;
  os << indent << "CenterOnDevice: " << m_CenterOnDevice << std::endl;
  os << indent << "SliceThickness: " << m_SliceThickness << std::endl;
  os << indent << "Supersampling: " << m_Supersampling << std::endl;
  os << indent << "DeviceBodyKind: " << (m_DeviceBodyKind == DeviceBody::None ? "None" : "Automatic") << std::endl;
  os << indent << "Tissue: " << m_Tissue << std::endl;
  os << indent << "NumberOfBones: " << m_NumberOfBones << std::endl;
  os << indent << "NumberOfCalcifications: " << m_NumberOfCalcifications << std::endl;
  os << indent << "NumberOfAirBubbles: " << m_NumberOfAirBubbles << std::endl;
  os << indent << "NumberOfStreakSources: " << m_NumberOfStreakSources << std::endl;
  os << indent << "Fiducials: " << m_Fiducials << std::endl;
  os << indent << "MarkerIntensity: " << m_MarkerIntensity << std::endl;
  os << indent << "NoiseSigma: " << m_NoiseSigma << std::endl;
  os << indent << "Seed: " << m_Seed << std::endl;
}

} // namespace itk
