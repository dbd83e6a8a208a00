/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkDicomStudyFolder_h
#define itkDicomStudyFolder_h

#include <string>
#include <vector>

namespace itk
{
/** How deep below the input folder a study folder's subfolders are searched for series. */
constexpr unsigned DicomStudyFolderDepth = 8;

/** Whether `path` is a DICOMDIR: a DICOM Part 10 file whose Media Storage SOP Class UID
 * (0002,0002) is Media Storage Directory Storage (1.2.840.10008.1.3.10), whatever its name. */
bool
IsDicomDirFile(const std::string & path);

/** The files a DICOMDIR's directory records reference (Referenced File ID (0004,1500), relative
 * to the DICOMDIR's folder), each once, in the order of the records. The DICOMDIR's element
 * structure is walked (itkDicomFileStructure.h) before GDCM reads it. Throws DicomInputRefused
 * naming the DICOMDIR when it cannot be read, is malformed or references no file; a record whose
 * file ID leaves the folder ("..", an absolute path) is skipped. */
std::vector<std::string>
ReadDicomDirFiles(const std::string & dicomdir);

/** The files of a DICOM input, for ScanDicomDirectory:
 * - a DICOMDIR (the file, or one named DICOMDIR in the folder given): its referenced files;
 * - a folder: its regular files and those of its subfolders, down to DicomStudyFolderDepth
 *   levels, symbolic links followed and each folder searched once (a link back to a folder
 *   already searched is not followed again), each file once; dangling links kept (the header
 *   check reports them unreadable);
 * - any other file: itself.
 * Sorted by path. Throws DicomInputRefused when `path` is neither a readable folder nor a file. */
std::vector<std::string>
ListDicomInputFiles(const std::string & path);

} // namespace itk

#endif
