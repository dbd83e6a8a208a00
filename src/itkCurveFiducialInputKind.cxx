/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "itkCurveFiducialInputKind.h"

#include "cfrEnumNames.h"
#include "itkDicomStudyFolder.h"

#include <filesystem>
#include <fstream>

namespace itk
{
namespace
{
constexpr cfr::EnumNames<CurveFiducialInputKindEnum, 4> InputKindNames{
  { { CurveFiducialInputKindEnum::Missing, "missing" },
    { CurveFiducialInputKindEnum::DicomDirectory, "dicom-directory" },
    { CurveFiducialInputKindEnum::DicomFile, "dicom-file" },
    { CurveFiducialInputKindEnum::Volume, "volume" } }
};
} // namespace

bool
HasDicomPreamble(const std::string & path)
{
  std::ifstream in(path, std::ios::binary);
  char          magic[132] = {};
  return in.read(magic, sizeof magic) && std::string(magic + 128, 4) == "DICM";
}

CurveFiducialInputKindEnum
CurveFiducialInputKindOf(const std::string & path)
{
  std::error_code ec;
  if (path.empty() || !std::filesystem::exists(path, ec))
  {
    return CurveFiducialInputKindEnum::Missing;
  }
  if (std::filesystem::is_directory(path, ec) || IsDicomDirFile(path)) // a DICOMDIR stands for its folder
  {
    return CurveFiducialInputKindEnum::DicomDirectory;
  }
  return HasDicomPreamble(path) ? CurveFiducialInputKindEnum::DicomFile : CurveFiducialInputKindEnum::Volume;
}

std::string
ToString(CurveFiducialInputKindEnum kind)
{
  return cfr::NameOf(InputKindNames, kind);
}

} // namespace itk
