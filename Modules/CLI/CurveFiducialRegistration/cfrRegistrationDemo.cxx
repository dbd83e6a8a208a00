/*=========================================================================
 *  CurveFiducialRegistration — the registration tool's demo.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrRegistrationDemo.h"

#include "cfrPatternFile.h"
#include "cfrRegistrationReport.h"
#include "itkCurveFiducialImageFile.h"
#include "itkCurveFiducialPhantomGenerator.h"

#include <cmath>
#include <cstdlib>
#include <iomanip>
#include <iostream>

namespace cfr
{
namespace cli
{
namespace
{
constexpr double Pi = 3.14159265358979323846;

double
RotationAngleDegrees(const Matrix3 & a, const Matrix3 & b)
{
  return VectorFromRotation(a.transpose() * b).norm() * 180 / Pi;
}

// The demo's directory: a new one in $TMPDIR (or /tmp).
std::string
DemoDirectory()
{
  const char *      tmp = std::getenv("TMPDIR");
  const std::string parent = tmp && *tmp ? tmp : "/tmp";
  std::string       pattern = parent + "/CurveFiducialDemo-XXXXXX";
  if (!mkdtemp(&pattern[0]))
  {
    throw ToolError(ExitOutputFailed,
                    "cannot create a temporary directory in " + parent + "; set TMPDIR to a writable directory");
  }
  return pattern;
}

// A tilted, rolled, shifted frame in a CT: the truth the registration must recover.
RigidTransform
DemoImageFromDevice()
{
  RigidTransform imageFromDevice;
  imageFromDevice.R =
    (Eigen::AngleAxisd(35 * Pi / 180, Vector3::UnitZ()) * Eigen::AngleAxisd(12 * Pi / 180, Vector3::UnitX()))
      .toRotationMatrix();
  imageFromDevice.b = Vector3(12.0, -8.0, 40.0);
  return imageFromDevice;
}

// The demo's phantom as a DICOM series and its truth in `directory`; returns the series' directory.
std::string
WriteDemoPhantom(const std::string & directory, itk::CurveFiducialPhantomGenerator * generator,
                 ProgressReporter & progress)
{
  progress.StartStage("Phantom", "Rendering a CT phantom of pattern " + generator->GetPattern().GetName());
  generator->SetModality(itk::CurveFiducialPhantomGenerator::Modality::CT);
  generator->SetSize({ { 112, 112, 48 } });
  generator->SetSpacing(Vector3(0.7, 0.7, 1.5));
  generator->SetTissue(true);
  generator->SetSeed(2026);
  itk::CurveFiducialImageType::Pointer phantom = generator->Generate();
  progress.Update(0.7);
  const std::string      dicom = directory + "/dicom";
  itk::DicomWriteOptions dicomOptions;
  dicomOptions.seriesDescription = "CurveFiducialRegistration demo phantom";
  itk::WriteDicomSeries(phantom, dicom, dicomOptions);
  generator->WriteTruth(directory + "/truth.json", directory + "/truth_image_from_device.tfm");
  progress.EndStage();
  return dicom;
}

// The recovered pose, and the error at each target, against the phantom's truth.
void
PrintDemoComparison(const RigidTransform & imageFromDevice, const DemoRegistration & demo)
{
  const PoseResult &   result = demo.result;
  const RigidTransform estimate = result.deviceFromImage.Inverse();
  std::cout << std::fixed << std::setprecision(3);
  std::cout << "Recovered against the truth (image_from_device):\n"
            << "  truth      " << DescribeRigidTransform(imageFromDevice) << "\n"
            << "  recovered  " << DescribeRigidTransform(estimate) << "\n"
            << "  error      rotation " << RotationAngleDegrees(imageFromDevice.R, estimate.R) << " deg, translation "
            << (imageFromDevice.b - estimate.b).norm() << " mm (at the device origin)\n";
  for (std::size_t t = 0; t < demo.targets.size(); ++t)
  {
    const Vector3 device = imageFromDevice.Inverse()(demo.targets[t]);
    const double  actual = (estimate(device) - imageFromDevice(device)).norm();
    const double  predicted = PredictTargetError(result, result.deviceFromImage(demo.targets[t]));
    std::cout << "  target " << t + 1 << "   TRE " << actual << " mm (predicted RMS ";
    if (std::isfinite(predicted))
    {
      std::cout << predicted << " mm)\n";
    }
    else
    {
      std::cout << "unavailable)\n";
    }
  }
}

} // namespace

int
RunRegistrationDemo(const Arguments & args, ProgressReporter::Mode mode)
{
  const std::string directory = DemoDirectory();
  std::cout << "CurveFiducialRegistration demo: no input given, so a phantom is made in " << directory << "\n"
            << "(run with --help for the options)\n"
            << std::endl;

  ProgressReporter progress(mode, { { "Phantom", 3 }, { "Reading", 1 }, { "Registering", 4 }, { "Writing", 1 } });
  FiducialPattern  pattern;
  try
  {
    pattern = LoadPattern(args.GetString("pattern"));
  }
  catch (const PatternError & e)
  {
    throw ToolError(ExitBadArguments, std::string("--pattern: ") + e.what());
  }
  const RigidTransform imageFromDevice = DemoImageFromDevice();
  auto                 generator = itk::CurveFiducialPhantomGenerator::New();
  generator->SetPattern(pattern);
  generator->SetImageFromDevice(imageFromDevice);
  DemoRegistration demo;
  demo.input = WriteDemoPhantom(directory, generator, progress);

  // Targets: the frame's centre and a point 40 mm beyond its tip, as a needle target might be.
  const Vector3 centre = generator->DeviceCenter();
  for (const Vector3 & t : { centre, Vector3(centre + Vector3(0, 0, 80)) })
  {
    demo.targets.push_back(imageFromDevice(t));
  }
  demo.outputTransform = directory + "/image_from_robot.tfm";
  demo.outputReport = directory + "/report.json";
  demo.qcPicture = directory + "/qc.png";
  RunDemoRegistration(args, progress, demo);

  std::cout << demo.summary << "\n\n";
  PrintDemoComparison(imageFromDevice, demo);
  std::cout << "\nFiles:\n  phantom (DICOM)   " << demo.input << "\n  truth             " << directory
            << "/truth.json, " << directory << "/truth_image_from_device.tfm\n  transform         "
            << demo.outputTransform << " (image_from_robot; load it in 3D Slicer)\n  report            "
            << demo.outputReport << "\n  QC picture        " << demo.qcPicture << "\n";
  return ExitSuccess;
}

} // namespace cli
} // namespace cfr
