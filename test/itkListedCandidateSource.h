/*=========================================================================
 *  CurveFiducialRegistration — a second candidate source, for the tests: candidates given as
 *  a list of slices (as a points file gives them), not found in the pixels. All a new source
 *  takes is this one file: the interface's three streaming steps and PrintSelf.
 *=========================================================================*/
#ifndef itkListedCandidateSource_h
#define itkListedCandidateSource_h

#include "itkFiducialCandidateSource.h"
#include "itkSlicePlane.h"

#include <vector>

namespace itk
{
namespace testing
{
/** \class ListedCandidateSource
 * \brief A FiducialCandidateSource whose candidates are a given list of slices: slice k of the
 * input is the listed slice of index k (its plane, field and the candidates inside the region
 * of interest and mask), or, if none is listed, the image's slice plane where nothing could
 * show (an empty field: no crossing is expected there).
 * The pixels are not read.
 * \ingroup CurveFiducialRegistration
 */
template <typename TInputImage>
class ListedCandidateSource : public FiducialCandidateSource<TInputImage>
{
public:
  ITK_DISALLOW_COPY_AND_MOVE(ListedCandidateSource);

  using Self = ListedCandidateSource;
  using Superclass = FiducialCandidateSource<TInputImage>;
  using Pointer = SmartPointer<Self>;
  using InputPixelType = typename Superclass::InputPixelType;

  itkNewMacro(Self);
  itkTypeMacro(ListedCandidateSource, FiducialCandidateSource);

  void
  SetList(const std::vector<FiducialCandidateSlice> & slices)
  {
    m_List = slices;
    this->Modified();
  }

  void
  BeginSlices() override
  {
    if (!this->GetInput())
    {
      itkExceptionMacro("no input image: SetInput (the grid, at least) before BeginSlices");
    }
    const auto region = this->GetInput()->GetBufferedRegion();
    m_KStart = region.GetIndex()[2];
    m_Slices.assign(region.GetSize()[2], FiducialCandidateSlice());
    m_Begun = true;
  }

  void
  AddSlice(IndexValueType k, const InputPixelType *) override
  {
    if (!m_Begun || k < m_KStart || k >= m_KStart + IndexValueType(m_Slices.size()))
    {
      itkExceptionMacro("AddSlice(" << k << "): call BeginSlices first, with k a slice index of the input's region");
    }
    FiducialCandidateSlice & out = m_Slices[k - m_KStart]; // this call's own slot: safe from any thread
    out.sliceIndex = int(k);
    out.plane = SlicePlane(this->GetInput(), k);
    out.fieldMin = cfr::Vector2(1, 1);
    out.fieldMax = cfr::Vector2(0, 0);
    for (const FiducialCandidateSlice & listed : m_List)
    {
      if (listed.sliceIndex == k)
      {
        out.plane = listed.plane;
        out.fieldMin = listed.fieldMin;
        out.fieldMax = listed.fieldMax;
        for (const FiducialCandidate & c : listed.candidates)
        {
          if (this->InsideRegionAndMask(c.position))
          {
            out.candidates.push_back(c);
          }
        }
      }
    }
  }

  FiducialCandidateSet::Pointer
  EndSlices() override
  {
    if (!m_Begun)
    {
      itkExceptionMacro("EndSlices without BeginSlices");
    }
    auto set = FiducialCandidateSet::New();
    set->SetSlices(std::move(m_Slices));
    m_Slices.clear();
    m_Begun = false;
    return set;
  }

protected:
  ListedCandidateSource() = default;
  ~ListedCandidateSource() override = default;

  void
  PrintSelf(std::ostream & os, Indent indent) const override
  {
    Superclass::PrintSelf(os, indent);
    os << indent << "ListedSlices: " << m_List.size() << std::endl;
  }

private:
  std::vector<FiducialCandidateSlice> m_List;
  std::vector<FiducialCandidateSlice> m_Slices; // between BeginSlices and EndSlices
  IndexValueType                      m_KStart = 0;
  bool                                m_Begun = false;
};
} // namespace testing
} // namespace itk

#endif
