/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkDicomSeriesChoiceNeeded_h
#define itkDicomSeriesChoiceNeeded_h

#include "itkMacro.h"

#include <string>

namespace itk
{
/** \class DicomSeriesChoiceNeeded
 * \brief A DICOM directory holds several image series and none was chosen; the description
 * lists each (its Series Instance UID, modality, files, description) to choose from.
 * \ingroup CurveFiducialRegistration
 */
class DicomSeriesChoiceNeeded : public ExceptionObject
{
public:
  DicomSeriesChoiceNeeded(const char * file, unsigned int line, const std::string & message)
    : ExceptionObject(file, line, message, "CurveFiducialImageFile")
  {}
  const char *
  GetNameOfClass() const override
  {
    return "DicomSeriesChoiceNeeded";
  }
};

} // namespace itk

#endif
