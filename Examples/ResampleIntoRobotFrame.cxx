/*=========================================================================
 *  CurveFiducialRegistration — example: register an image to the robot through its
 *  fiducials and resample it into robot coordinates, as one ITK pipeline.
 *
 *  ResampleIntoRobotFrame <image file or DICOM directory> <output image> [pattern] [robot_from_device transform]
 *
 *  reader → CurveFiducialImageRegistrationFilter → ResampleImageFilter → writer: the
 *  registration's image_from_robot output is the resampler's transform input as it is, and
 *  the writer's one Update() reads, detects, registers, resamples and writes.
 *=========================================================================*/
#include "cfrPatternFile.h"
#include "itkCurveFiducialImageRegistrationFilter.h"
#include "itkCurveFiducialTransformFile.h"

#include "itkGDCMImageIO.h"
#include "itkGDCMSeriesFileNames.h"
#include "itkImageFileReader.h"
#include "itkImageFileWriter.h"
#include "itkImageSeriesReader.h"
#include "itkResampleImageFilter.h"

#include <cstdio>
#include <filesystem>
#include <iostream>

using ImageType = itk::Image<float, 3>;

namespace
{
// A DICOM directory (its first series) or one image file: either way an image source.
itk::ImageSource<ImageType>::Pointer
MakeReader(const std::string & path)
{
  if (std::filesystem::is_directory(path))
  {
    auto names = itk::GDCMSeriesFileNames::New();
    names->SetDirectory(path);
    auto reader = itk::ImageSeriesReader<ImageType>::New();
    reader->SetImageIO(itk::GDCMImageIO::New());
    reader->SetFileNames(names->GetInputFileNames());
    return reader.GetPointer();
  }
  auto reader = itk::ImageFileReader<ImageType>::New();
  reader->SetFileName(path);
  return reader.GetPointer();
}

// The output grid, chosen in robot coordinates before anything ran: the frame's bounding box
// and 10 mm around it, 0.5 mm voxels along the robot's axes.
void
SetRobotGrid(itk::ResampleImageFilter<ImageType, ImageType> * resampler, const cfr::FiducialPattern & pattern,
             const cfr::RigidTransform & robotFromDevice)
{
  cfr::Vector3 lo = cfr::Vector3::Constant(1e300), hi = -lo;
  for (std::size_t f = 0; f < pattern.size(); ++f)
  {
    const cfr::FiducialCurve & c = pattern.Curve(f);
    for (int i = 0; i <= 100; ++i)
    {
      const cfr::Vector3 x = robotFromDevice(c.Position(c.GetS0() + (c.GetS1() - c.GetS0()) * i / 100.0));
      lo = lo.cwiseMin(x);
      hi = hi.cwiseMax(x);
    }
  }
  const double           margin = 10;
  ImageType::SpacingType spacing;
  spacing.Fill(0.5);
  ImageType::SizeType  size;
  ImageType::PointType origin;
  for (unsigned d = 0; d < 3; ++d)
  {
    origin[d] = lo[d] - margin;
    size[d] = static_cast<itk::SizeValueType>((hi[d] - lo[d] + 2 * margin) / spacing[d]) + 1;
  }
  resampler->SetOutputOrigin(origin);
  resampler->SetOutputSpacing(spacing);
  resampler->SetSize(size); // the direction stays the identity: the robot's axes
}
} // namespace

int
main(int argc, char * argv[])
{
  if (argc < 3)
  {
    std::cerr << "usage: " << argv[0]
              << " <image file or DICOM directory> <output image> [pattern] [robot_from_device transform]\n";
    return EXIT_FAILURE;
  }
  try
  {
    const cfr::FiducialPattern pattern = cfr::LoadPattern(argc > 3 ? argv[3] : "paper");
    const cfr::RigidTransform robotFromDevice = argc > 4 ? itk::ReadRigidTransformFile(argv[4]) : cfr::RigidTransform();

    itk::ImageSource<ImageType>::Pointer reader = MakeReader(argv[1]);

    auto registration = itk::CurveFiducialImageRegistrationFilter<ImageType>::New();
    registration->SetInput(reader->GetOutput());
    registration->SetPattern(pattern);
    registration->SetRobotFromDevice(robotFromDevice);

    auto resampler = itk::ResampleImageFilter<ImageType, ImageType>::New();
    resampler->SetInput(reader->GetOutput());
    resampler->SetTransformInput(registration->GetTransformOutput()); // image_from_robot, as it is
    SetRobotGrid(resampler, pattern, robotFromDevice);

    auto writer = itk::ImageFileWriter<ImageType>::New();
    writer->SetInput(resampler->GetOutput());
    writer->SetFileName(argv[2]);
    writer->Update(); // the whole chain, once

    // The status is known once the pipeline ran: a pose that is not certain is not kept.
    const cfr::PoseResult & result = registration->GetResult();
    std::cout << "status: " << cfr::ToString(result.status) << " (" << result.message << "), RMS residual "
              << result.rmsResidual << " mm, " << registration->GetCandidates()->GetNumberOfCandidates()
              << " candidates\nimage_from_robot:\n"
              << registration->GetImageFromRobot().Matrix() << "\n";
    if (!result.Succeeded())
    {
      std::remove(argv[2]);
      std::cerr << "error: the registration is " << cfr::ToString(result.status) << "; nothing written\n";
      return EXIT_FAILURE;
    }
    std::cout << "wrote " << argv[2] << " in robot coordinates\n";
  }
  catch (const std::exception & e)
  {
    std::cerr << "error: " << e.what() << "\n";
    return EXIT_FAILURE;
  }
  return EXIT_SUCCESS;
}
