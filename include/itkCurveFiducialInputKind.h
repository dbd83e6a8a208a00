/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkCurveFiducialInputKind_h
#define itkCurveFiducialInputKind_h

#include <string>

namespace itk
{
/** What an image input is, decided once from its path (CurveFiducialInputKindOf): how it is
 * read (a DICOM series or file slice by slice, a volume file whole) and what the report calls it.
 * \ingroup CurveFiducialRegistration */
enum class CurveFiducialInputKindEnum
{
  Missing,        ///< nothing at the path
  DicomDirectory, ///< a directory (its series, in subfolders too) or a DICOMDIR (its files' series)
  DicomFile,      ///< a DICOM Part 10 file ("DICM" after the 128-byte preamble), whatever its name
  Volume          ///< any other file: a volume file, its reader chosen by its extension
};

/** What `path` is: a directory, a file with DICOM's preamble, another file, or nothing. */
CurveFiducialInputKindEnum
CurveFiducialInputKindOf(const std::string & path);

/** Whether the input is read as DICOM (a directory or a DICOM file). */
inline bool
IsDicomInput(CurveFiducialInputKindEnum kind)
{
  return kind == CurveFiducialInputKindEnum::DicomDirectory || kind == CurveFiducialInputKindEnum::DicomFile;
}

/** Whether `path` is a DICOM Part 10 file: "DICM" after a 128-byte preamble, whatever its name. */
bool
HasDicomPreamble(const std::string & path);

/** The kind's name in the report: "missing", "dicom-directory", "dicom-file" or "volume". */
std::string
ToString(CurveFiducialInputKindEnum kind);

} // namespace itk

#endif
