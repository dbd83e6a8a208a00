/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "itkFiducialCandidateSet.h"

namespace itk
{
void
FiducialCandidateSet::SetSlices(SliceContainer slices)
{
  m_Slices = std::move(slices);
  this->Modified();
}

std::size_t
FiducialCandidateSet::GetNumberOfCandidates() const
{
  std::size_t n = 0;
  for (const FiducialCandidateSlice & s : m_Slices)
  {
    n += s.candidates.size();
  }
  return n;
}

std::vector<cfr::SliceObservation>
FiducialCandidateSet::ToObservations() const
{
  std::vector<cfr::SliceObservation> observations;
  observations.reserve(m_Slices.size());
  for (const FiducialCandidateSlice & s : m_Slices)
  {
    cfr::SliceObservation o;
    o.plane = s.plane;
    o.fieldMin = s.fieldMin;
    o.fieldMax = s.fieldMax;
    for (const FiducialCandidate & c : s.candidates)
    {
      cfr::ObservedPoint p;
      p.position = c.position;
      p.area = c.area;
      p.weight = c.weight;
      p.label = c.label;
      o.points.push_back(p);
    }
    observations.push_back(std::move(o));
  }
  return observations;
}

void
FiducialCandidateSet::SetObservations(const std::vector<cfr::SliceObservation> & observations)
{
  SliceContainer slices;
  slices.reserve(observations.size());
  for (std::size_t k = 0; k < observations.size(); ++k)
  {
    FiducialCandidateSlice s;
    s.sliceIndex = static_cast<int>(k);
    s.plane = observations[k].plane;
    s.fieldMin = observations[k].fieldMin;
    s.fieldMax = observations[k].fieldMax;
    for (const cfr::ObservedPoint & p : observations[k].points)
    {
      FiducialCandidate c;
      c.position = p.position;
      c.area = p.area;
      c.weight = p.weight;
      c.label = p.label;
      s.candidates.push_back(c);
    }
    slices.push_back(std::move(s));
  }
  this->SetSlices(std::move(slices));
}

void
FiducialCandidateSet::Initialize()
{
  Superclass::Initialize();
  m_Slices.clear();
}

void
FiducialCandidateSet::Graft(const DataObject * data)
{
  if (const auto * other = dynamic_cast<const Self *>(data))
  {
    m_Slices = other->m_Slices;
  }
}

void
FiducialCandidateSet::PrintSelf(std::ostream & os, Indent indent) const
{
  Superclass::PrintSelf(os, indent);
  os << indent << "Slices: " << m_Slices.size() << ", candidates: " << GetNumberOfCandidates() << std::endl;
  for (const FiducialCandidateSlice & s : m_Slices)
  {
    os << indent.GetNextIndent() << "slice " << s.sliceIndex << ": " << s.candidates.size() << " candidates";
    for (const FiducialCandidate & c : s.candidates)
    {
      os << " [" << c.position.transpose() << "; area " << c.area << " mm², mean " << c.meanIntensity << ", roundness "
         << c.roundness << "]";
    }
    os << std::endl;
  }
}

} // namespace itk
