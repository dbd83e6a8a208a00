/*=========================================================================
 *  CurveFiducialRegistration — the pipeline's stages timed on a CT phantom (not a test).
 *
 *  CurveFiducialPipelineBenchmark [nx ny nz [sx sy sz [workdir]]]
 *  default: 512 512 200, 0.5 0.5 1.0 mm, the build's test/tmp directory.
 *
 *  Generates the phantom (paper frame, tilted, in tissue with bones, calcifications and air
 *  bubbles, 20 HU noise), writes it as a DICOM series and as NRRD, then times: read (DICOM
 *  series, NRRD), detect, register, resample into robot coordinates; prints the TRE.
 *=========================================================================*/
#include "itkCurveFiducialImageFile.h"
#include "itkCurveFiducialPhantomGenerator.h"
#include "itkCurveFiducialRegistrationFilter.h"
#include "itkFiducialCandidateDetector.h"
#include "itkResampleIntoRobotFrameImageFilter.h"

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <iostream>

namespace
{
double
Seconds(std::chrono::steady_clock::time_point start)
{
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}
} // namespace

int
main(int argc, char * argv[])
{
  unsigned     size[3] = { 512, 512, 200 };
  cfr::Vector3 spacing(0.5, 0.5, 1.0);
  for (int i = 0; i < 3 && argc > 1 + i; ++i)
  {
    size[i] = unsigned(std::atoi(argv[1 + i]));
  }
  for (int i = 0; i < 3 && argc > 4 + i; ++i)
  {
    spacing[i] = std::atof(argv[4 + i]);
  }
  const std::string work = argc > 7 ? argv[7] : std::string(CFR_TEST_TEMP) + "/benchmark";
  std::filesystem::remove_all(work);
  std::filesystem::create_directories(work);

  using ImageType = itk::CurveFiducialImageType;
  const cfr::FiducialPattern pattern = cfr::FiducialPattern::Paper();
  cfr::RigidTransform        imageFromDevice;
  imageFromDevice.R = (Eigen::AngleAxisd(0.3, cfr::Vector3(0.6, 0.8, 0)) * Eigen::AngleAxisd(2.0, cfr::Vector3::UnitZ())).toRotationMatrix();
  imageFromDevice.b = cfr::Vector3(3, -4, 5);

  auto phantom = itk::CurveFiducialPhantomGenerator::New();
  phantom->SetPattern(pattern);
  phantom->SetImageFromDevice(imageFromDevice);
  phantom->SetSize({ size[0], size[1], size[2] });
  phantom->SetSpacing(spacing);
  phantom->SetTissue(true);
  auto               t0 = std::chrono::steady_clock::now();
  ImageType::Pointer image = phantom->Generate();
  const double       tGenerate = Seconds(t0);
  t0 = std::chrono::steady_clock::now();
  itk::WriteDicomSeries(image, work + "/dicom", {});
  const double tWriteDicom = Seconds(t0);
  itk::WriteCurveFiducialImage(image, work + "/phantom.nrrd", false);
  image = nullptr;

  t0 = std::chrono::steady_clock::now();
  ImageType::Pointer fromDicom = itk::ReadCurveFiducialImage(work + "/dicom");
  const double       tReadDicom = Seconds(t0);
  fromDicom = nullptr;
  t0 = std::chrono::steady_clock::now();
  ImageType::Pointer input = itk::ReadCurveFiducialImage(work + "/phantom.nrrd");
  const double       tReadNrrd = Seconds(t0);

  auto detector = itk::FiducialCandidateDetector<ImageType>::New();
  detector->SetInput(input);
  detector->SetPattern(pattern);
  t0 = std::chrono::steady_clock::now();
  detector->Update();
  const double tDetect = Seconds(t0);

  auto registration = itk::CurveFiducialRegistrationFilter::New();
  registration->SetCandidates(detector->GetOutput());
  registration->SetPattern(pattern);
  t0 = std::chrono::steady_clock::now();
  registration->Update();
  const double tRegister = Seconds(t0);

  t0 = std::chrono::steady_clock::now();
  ImageType::Pointer resampled = itk::ResampleIntoRobotFrame<ImageType>(input, registration->GetTransform());
  const double       tResample = Seconds(t0);

  double                    sum = 0;
  int                       n = 0;
  const cfr::RigidTransform estimate = registration->GetImageFromDevice();
  for (double z = 0; z <= 75; z += 15)
  {
    for (double rho : { 0.0, 30.0, 60.0 })
    {
      for (int k = 0; k < 8; ++k)
      {
        const cfr::Vector3 x(rho * std::cos(k * M_PI / 4), rho * std::sin(k * M_PI / 4), z);
        sum += (estimate(x) - imageFromDevice(x)).squaredNorm();
        ++n;
      }
    }
  }
  const auto rs = resampled->GetLargestPossibleRegion().GetSize();
  std::cout << "CT phantom " << size[0] << "x" << size[1] << "x" << size[2] << " voxels of " << spacing.transpose()
            << " mm, threads " << itk::MultiThreaderBase::GetGlobalDefaultNumberOfThreads() << "\n"
            << "  generate           " << tGenerate << " s\n"
            << "  write DICOM series " << tWriteDicom << " s\n"
            << "  read DICOM series  " << tReadDicom << " s\n"
            << "  read NRRD          " << tReadNrrd << " s\n"
            << "  detect             " << tDetect << " s (" << detector->GetOutput()->GetNumberOfCandidates()
            << " candidates in " << detector->GetOutput()->GetSlices().size() << " slices)\n"
            << "  register           " << tRegister << " s (" << cfr::ToString(registration->GetResult().status)
            << ", RMS residual " << registration->GetResult().rmsResidual << " mm)\n"
            << "  resample           " << tResample << " s (output " << rs[0] << "x" << rs[1] << "x" << rs[2] << ")\n"
            << "  RMS TRE            " << std::sqrt(sum / n) << " mm (targets within 60 mm of the axis, z 0..75)\n";
  std::filesystem::remove_all(work);
  return EXIT_SUCCESS;
}
