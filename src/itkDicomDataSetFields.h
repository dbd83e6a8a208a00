/*=========================================================================
 *  CurveFiducialRegistration — ITK layer (private to src/).
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkDicomDataSetFields_h
#define itkDicomDataSetFields_h

#include "gdcmDataSet.h"

#include <charconv>
#include <cmath>
#include <cstdint>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

namespace itk
{
/** The text without the blanks and NULs DICOM pads values with. */
inline std::string
DicomTrim(std::string s)
{
  const auto blank = [](char c) { return c == ' ' || c == '\0' || c == '\t' || c == '\r' || c == '\n'; };
  while (!s.empty() && blank(s.back()))
  {
    s.pop_back();
  }
  std::size_t b = 0;
  while (b < s.size() && blank(s[b]))
  {
    ++b;
  }
  return s.substr(b);
}

/** \class DicomDataSetFields
 * \brief The fields of one data set, read without GDCM's Attribute (it asserts on a wrong value
 * count). \ingroup CurveFiducialRegistration */
class DicomDataSetFields
{
public:
  explicit DicomDataSetFields(const gdcm::DataSet & ds)
    : m_DataSet(ds)
  {}

  const gdcm::DataElement *
  Find(std::uint16_t group, std::uint16_t element) const
  {
    const gdcm::Tag tag(group, element);
    return m_DataSet.FindDataElement(tag) ? &m_DataSet.GetDataElement(tag) : nullptr;
  }
  bool
  Has(std::uint16_t group, std::uint16_t element) const
  {
    const gdcm::DataElement * de = Find(group, element);
    return de && de->GetByteValue() && de->GetByteValue()->GetLength() > 0;
  }
  // The raw value ("" when absent or empty).
  std::string
  Bytes(std::uint16_t group, std::uint16_t element) const
  {
    const gdcm::DataElement * de = Find(group, element);
    const gdcm::ByteValue *   bv = de ? de->GetByteValue() : nullptr;
    return bv && bv->GetPointer() ? std::string(bv->GetPointer(), bv->GetLength()) : std::string();
  }
  std::string
  Text(std::uint16_t group, std::uint16_t element) const
  {
    return DicomTrim(Bytes(group, element));
  }
  // A US value (binary, little endian): nullopt when absent, of another VR or another length.
  std::optional<unsigned>
  UnsignedShort(std::uint16_t group, std::uint16_t element) const
  {
    const gdcm::DataElement * de = Find(group, element);
    if (!de || (de->GetVR() != gdcm::VR::INVALID && de->GetVR() != gdcm::VR::US))
    {
      return std::nullopt;
    }
    const std::string b = Bytes(group, element);
    if (b.size() != 2)
    {
      return std::nullopt;
    }
    return static_cast<unsigned>(static_cast<unsigned char>(b[0]) | (static_cast<unsigned char>(b[1]) << 8));
  }
  // The numbers of a DS or IS value, split at backslashes; a value that does not parse is NaN.
  std::vector<double>
  Numbers(std::uint16_t group, std::uint16_t element) const
  {
    std::vector<double> values;
    std::istringstream  parts(Bytes(group, element));
    std::string         part;
    while (std::getline(parts, part, '\\'))
    {
      part = DicomTrim(part);
      const char * begin = part.c_str() + (!part.empty() && part[0] == '+' ? 1 : 0);
      const char * end = part.c_str() + part.size();
      double       v = std::nan("");
      const auto   r = std::from_chars(begin, end, v);
      values.push_back(r.ec == std::errc() && r.ptr == end && begin != end ? v : std::nan(""));
    }
    return values;
  }

  const gdcm::DataSet &
  DataSet() const
  {
    return m_DataSet;
  }

private:
  const gdcm::DataSet & m_DataSet;
};

} // namespace itk

#endif
