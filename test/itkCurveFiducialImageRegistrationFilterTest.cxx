/*=========================================================================
 *  CurveFiducialRegistration — the pipeline as a user composes it: reader → the composite
 *  registration filter → ResampleImageFilter → writer, run by one Update(); what a second
 *  Update() and a changed parameter or input re-run; the decisions the registration filter
 *  takes around the solver (starting point, fallback, no candidates).
 *=========================================================================*/
#include "itkCurveFiducialTestUtilities.h"

#include "itkCurveFiducialImageFile.h"
#include "itkCurveFiducialImageRegistrationFilter.h"
#include "itkCurveFiducialRegistrationFilter.h"
#include "itkImageFileReader.h"
#include "itkImageFileWriter.h"
#include "itkResampleImageFilter.h"
#include "itkResampleIntoRobotFrameImageFilter.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <type_traits>

namespace
{
using ImageType = itk::CurveFiducialImageType;
using RegistrationType = itk::CurveFiducialImageRegistrationFilter<ImageType>;
using ResamplerType = itk::ResampleImageFilter<ImageType, ImageType>;

// The decorated transform output is what ResampleImageFilter::SetTransformInput takes.
static_assert(std::is_same<RegistrationType::DecoratedTransformType, ResamplerType::DecoratedTransformType>::value,
              "the registration's output must compose with ResampleImageFilter");
static_assert(std::is_same<itk::CurveFiducialRegistrationFilter::DecoratedTransformType,
                           ResamplerType::DecoratedTransformType>::value,
              "the registration's output must compose with ResampleImageFilter");

/** The paper's frame in a small CT at a known pose, written as NRRD once per test program. */
struct PhantomFile
{
  std::string         path;
  cfr::RigidTransform imageFromDevice;
};

const PhantomFile &
Phantom()
{
  static const PhantomFile file = [] {
    PhantomFile f;
    f.imageFromDevice.R = itk::testing::TiltRoll(0.15, 0.8, 2.0);
    f.imageFromDevice.b = cfr::Vector3(4, -3, 2);
    auto phantom = itk::CurveFiducialPhantomGenerator::New();
    phantom->SetImageFromDevice(f.imageFromDevice);
    phantom->SetSize({ 96, 96, 44 });
    phantom->SetSpacing(cfr::Vector3(0.8, 0.8, 2.0));
    phantom->SetSupersampling(2);
    phantom->SetSeed(9);
    f.path = itk::testing::TempPath("pipeline-phantom.nrrd");
    itk::WriteCurveFiducialImage(phantom->Generate(), f.path);
    return f;
  }();
  return file;
}

/** Counts the StartEvents of a process object: how many times it ran. */
struct RunCounter
{
  explicit RunCounter(itk::Object * object)
  {
    object->AddObserver(itk::StartEvent(), [this](const itk::EventObject &) { ++runs; });
  }
  int runs = 0;
};

/** reader → registration → ResampleImageFilter (a robot-frame grid around the device) → writer. */
struct Pipeline
{
  Pipeline()
  {
    reader->SetFileName(Phantom().path);
    registration->SetInput(reader->GetOutput());
    registration->SetPattern(cfr::FiducialPattern::Paper());
    resampler->SetInput(reader->GetOutput());
    resampler->SetTransformInput(registration->GetTransformOutput());
    // The grid is chosen in robot coordinates before any registration ran: the device's box.
    ResamplerType::SizeType size;
    size[0] = 71;
    size[1] = 71;
    size[2] = 86;
    ResamplerType::OriginPointType origin;
    origin[0] = -35;
    origin[1] = -35;
    origin[2] = -5;
    resampler->SetSize(size);
    resampler->SetOutputOrigin(origin);
    resampler->SetDefaultPixelValue(-1000);
    writer->SetInput(resampler->GetOutput());
    writer->SetFileName(itk::testing::TempPath("pipeline-robot.nrrd"));
  }

  itk::ImageFileReader<ImageType>::Pointer reader = itk::ImageFileReader<ImageType>::New();
  RegistrationType::Pointer                registration = RegistrationType::New();
  ResamplerType::Pointer                   resampler = ResamplerType::New();
  itk::ImageFileWriter<ImageType>::Pointer writer = itk::ImageFileWriter<ImageType>::New();
  RunCounter                               reads{ reader };
  RunCounter                               registrations{ registration };
  RunCounter                               resamplings{ resampler };
  RunCounter                               writes{ writer };
};

/** The intensity of `image` at a physical point (nearest voxel), or NaN outside it. */
double
ValueAt(const ImageType * image, const cfr::Vector3 & x)
{
  ImageType::PointType p;
  for (unsigned d = 0; d < 3; ++d)
  {
    p[d] = x[d];
  }
  ImageType::IndexType index;
  return image->TransformPhysicalPointToIndex(p, index) ? image->GetPixel(index) : std::nan("");
}

/** How many sampled points along the pattern's fiducials are bright (the marker) in a robot-frame image. */
int
BrightFiducialPoints(const ImageType * robot, const cfr::RigidTransform & robotFromDevice, int * sampled)
{
  const cfr::FiducialPattern pattern = cfr::FiducialPattern::Paper();
  int                        bright = 0;
  *sampled = 0;
  for (std::size_t f = 0; f < pattern.size(); ++f)
  {
    const cfr::FiducialCurve & c = pattern.Curve(f);
    for (int k = 1; k < 10; ++k)
    {
      const double value = ValueAt(robot, robotFromDevice(c.Position(c.GetS0() + (c.GetS1() - c.GetS0()) * k / 10.0)));
      if (std::isfinite(value) && value > -999)
      {
        ++*sampled;
        bright += value > 500 ? 1 : 0;
      }
    }
  }
  return bright;
}
} // namespace

TEST(CurveFiducialImageRegistrationFilter, OneUpdateRunsReaderRegistrationResamplingAndWriter)
{
  Pipeline pipeline;
  pipeline.writer->Update();
  EXPECT_EQ(pipeline.reads.runs, 1);
  EXPECT_EQ(pipeline.registrations.runs, 1);
  EXPECT_EQ(pipeline.resamplings.runs, 1);
  EXPECT_EQ(pipeline.writes.runs, 1);

  const RegistrationType * registration = pipeline.registration;
  ASSERT_TRUE(registration->GetResult().Succeeded()) << registration->GetResult().message;
  EXPECT_GT(registration->GetCandidates()->GetNumberOfCandidates(), 100u);
  ASSERT_NE(registration->GetTransform(), nullptr);
  // The output transform is the pose found, image_from_robot (robot = device without calibration).
  const cfr::RigidTransform truth = Phantom().imageFromDevice;
  for (const cfr::Vector3 & x : { cfr::Vector3(0, 0, 0), cfr::Vector3(25, 0, 75), cfr::Vector3(0, -25, 40) })
  {
    itk::Point<double, 3> p;
    for (unsigned d = 0; d < 3; ++d)
    {
      p[d] = x[d];
    }
    const auto y = registration->GetTransform()->TransformPoint(p);
    EXPECT_LT((cfr::Vector3(y[0], y[1], y[2]) - truth(x)).norm(), 0.2) << x.transpose();
  }

  // The written image is in robot coordinates: the fiducials lie where the pattern says.
  ImageType::Pointer robot = itk::ReadCurveFiducialImage(pipeline.writer->GetFileName());
  int                sampled = 0;
  const int          bright = BrightFiducialPoints(robot, cfr::RigidTransform(), &sampled);
  EXPECT_GE(sampled, 30);
  EXPECT_GE(bright, sampled - 2) << "of " << sampled << " points along the fiducials";
  EXPECT_LT(ValueAt(robot, cfr::Vector3(0, 0, 40)), 500) << "the frame's axis is not a fiducial";
}

TEST(CurveFiducialImageRegistrationFilter, ASecondUpdateDoesNothingAndAChangeRerunsWhatItConcerns)
{
  Pipeline pipeline;
  pipeline.writer->Update();
  const itk::ModifiedTimeType detected = pipeline.registration->GetCandidates()->GetMTime();
  const cfr::RigidTransform   firstPose = pipeline.registration->GetImageFromRobot();

  pipeline.writer->Update();
  EXPECT_EQ(pipeline.reads.runs, 1);
  EXPECT_EQ(pipeline.registrations.runs, 1) << "nothing changed: nothing may run again";
  EXPECT_EQ(pipeline.resamplings.runs, 1);

  // A calibration: the registration runs again (not the detection), and the resampling.
  cfr::RigidTransform robotFromDevice;
  robotFromDevice.b = cfr::Vector3(10, 0, 0);
  pipeline.registration->SetRobotFromDevice(robotFromDevice);
  pipeline.writer->Update();
  EXPECT_EQ(pipeline.reads.runs, 1);
  EXPECT_EQ(pipeline.registrations.runs, 2);
  EXPECT_EQ(pipeline.resamplings.runs, 2);
  EXPECT_EQ(pipeline.registration->GetCandidates()->GetMTime(), detected) << "a calibration must not re-detect";
  const cfr::RigidTransform shifted = pipeline.registration->GetImageFromRobot();
  EXPECT_LT((shifted(cfr::Vector3(10, 0, 0)) - firstPose(cfr::Vector3(0, 0, 0))).norm(), 1e-9);
  int sampled = 0;
  EXPECT_GE(BrightFiducialPoints(pipeline.resampler->GetOutput(), robotFromDevice, &sampled), sampled - 2);

  // A detection parameter re-detects; setting it to the value it has changes nothing.
  pipeline.registration->SetMaximumTilt(50);
  pipeline.writer->Update();
  EXPECT_EQ(pipeline.registrations.runs, 3);
  EXPECT_GT(pipeline.registration->GetCandidates()->GetMTime(), detected);
  pipeline.registration->SetMaximumTilt(50);
  pipeline.writer->Update();
  EXPECT_EQ(pipeline.registrations.runs, 3);

  // A changed input: read again, register again.
  const std::string copy = itk::testing::TempPath("pipeline-phantom-copy.nrrd");
  std::filesystem::copy_file(Phantom().path, copy, std::filesystem::copy_options::overwrite_existing);
  pipeline.reader->SetFileName(copy);
  pipeline.writer->Update();
  EXPECT_EQ(pipeline.reads.runs, 2);
  EXPECT_EQ(pipeline.registrations.runs, 4);
  EXPECT_TRUE(pipeline.registration->GetResult().Succeeded());
}

TEST(CurveFiducialImageRegistrationFilter, ResampleIntoRobotFrameRunsLazilyAndCoversTheInput)
{
  auto reader = itk::ImageFileReader<ImageType>::New();
  reader->SetFileName(Phantom().path);
  auto registration = RegistrationType::New();
  registration->SetInput(reader->GetOutput());
  using RobotResampler = itk::ResampleIntoRobotFrameImageFilter<ImageType>;
  auto resampler = RobotResampler::New();
  resampler->SetInput(reader->GetOutput());
  resampler->SetTransformInput(registration->GetTransformOutput());
  resampler->SetGridAxes(
    RobotResampler::GridAxesEnum::Robot); // index axes = robot axes, as BrightFiducialPoints samples
  resampler->SetIsotropicSpacing(1.0);
  resampler->SetDefaultPixelValue(-1000);
  RunCounter registrations(registration), resamplings(resampler);

  resampler->Update();
  resampler->Update();
  EXPECT_EQ(registrations.runs, 1);
  EXPECT_EQ(resamplings.runs, 1);
  ASSERT_TRUE(registration->GetResult().Succeeded()) << registration->GetResult().message;

  const ImageType * image = reader->GetOutput();
  const ImageType * robot = resampler->GetOutput();
  EXPECT_EQ(robot->GetSpacing()[0], 1.0);
  // The input's corners, taken into robot coordinates, fall inside the output grid.
  EXPECT_TRUE(itk::testing::CornersOutside<ImageType>(image, robot, registration->GetRobotFromImage()).empty());
  int sampled = 0;
  EXPECT_GE(BrightFiducialPoints(robot, cfr::RigidTransform(), &sampled), sampled - 2);
  EXPECT_GE(sampled, 30);
}

TEST(CurveFiducialImageRegistrationFilter, AnImageWithoutAFrameOutputsNoTransformAndTheNextInputRegisters)
{
  const std::string empty = itk::testing::TempPath("pipeline-empty.nrrd");
  {
    auto                blank = ImageType::New();
    ImageType::SizeType size;
    size.Fill(32);
    blank->SetRegions(size);
    blank->Allocate(true);
    itk::WriteCurveFiducialImage(blank, empty);
  }
  Pipeline pipeline;
  pipeline.reader->SetFileName(empty);
  try
  {
    pipeline.writer->Update();
    FAIL() << "an image without fiducials registered";
  }
  catch (const itk::CurveFiducialRegistrationException & e)
  {
    EXPECT_EQ(e.GetStatus(), cfr::PoseStatus::UnderDetermined) << e.GetDescription();
  }
  EXPECT_EQ(pipeline.registration->GetTransform(), nullptr) << "no pose, so no transform";
  EXPECT_EQ(pipeline.registration->GetCandidates()->GetNumberOfCandidates(), 0u);

  // The same pipeline, the phantom as input (after an exception ITK wants ResetPipeline()).
  pipeline.writer->ResetPipeline();
  pipeline.reader->SetFileName(Phantom().path);
  pipeline.writer->Update();
  ASSERT_TRUE(pipeline.registration->GetResult().Succeeded()) << pipeline.registration->GetResult().message;
  int sampled = 0;
  EXPECT_GE(BrightFiducialPoints(pipeline.resampler->GetOutput(), cfr::RigidTransform(), &sampled), sampled - 2);
}

TEST(CurveFiducialImageRegistrationFilter, PrintSelfNamesBothStages)
{
  auto registration = RegistrationType::New();
  registration->SetRegionOfInterest(cfr::Vector3(-1, -2, -3), cfr::Vector3(1, 2, 3));
  std::ostringstream os;
  registration->Print(os);
  EXPECT_NE(os.str().find("FiducialCandidateDetector"), std::string::npos);
  EXPECT_NE(os.str().find("CurveFiducialRegistrationFilter"), std::string::npos);
  EXPECT_NE(os.str().find("UseRegionOfInterest: 1"), std::string::npos);
}

// ---- The registration filter's decisions around the solver --------------------------------

namespace
{
/** Noise-free slices of the paper's frame at a pose, labelled or not, as candidates. */
itk::FiducialCandidateSet::Pointer
SimulatedCandidates(const cfr::RigidTransform & deviceFromImage, bool labelled)
{
  const cfr::FiducialPattern         pattern = cfr::FiducialPattern::Paper();
  std::vector<cfr::SliceObservation> slices;
  for (int k = 0; k < 5; ++k)
  {
    cfr::ImagePlane plane;
    plane.origin = cfr::Vector3(0, 0, 10.0 + 12.0 * k);
    slices.push_back(cfr::SimulateSlice(pattern, deviceFromImage, plane, labelled));
  }
  auto candidates = itk::FiducialCandidateSet::New();
  candidates->SetObservations(slices);
  return candidates;
}

cfr::RigidTransform
SomePose()
{
  cfr::RigidTransform deviceFromImage;
  deviceFromImage.R = cfr::RotationFromVector(cfr::Vector3(0.1, -0.15, 0.9));
  deviceFromImage.b = cfr::Vector3(2, -3, 1);
  return deviceFromImage;
}

double
PoseError(const cfr::RigidTransform & a, const cfr::RigidTransform & b)
{
  return (a.Matrix() - b.Matrix()).norm();
}
} // namespace

TEST(CurveFiducialRegistrationFilter, CandidatesFromObservationsKeepLabelsWeightsAndPlanes)
{
  std::vector<cfr::SliceObservation> slices(2);
  slices[1].plane.origin = cfr::Vector3(1, 2, 3);
  cfr::ObservedPoint p;
  p.position = cfr::Vector3(4, 5, 6);
  p.weight = 0.5;
  p.area = 7;
  p.label = 3;
  slices[1].points.push_back(p);
  auto candidates = itk::FiducialCandidateSet::New();
  candidates->SetObservations(slices);
  const std::vector<cfr::SliceObservation> back = candidates->ToObservations();
  ASSERT_EQ(back.size(), 2u);
  EXPECT_TRUE(back[0].points.empty());
  ASSERT_EQ(back[1].points.size(), 1u);
  EXPECT_EQ(back[1].plane.origin, slices[1].plane.origin);
  EXPECT_EQ(back[1].points[0].position, p.position);
  EXPECT_EQ(back[1].points[0].weight, 0.5);
  EXPECT_EQ(back[1].points[0].area, 7);
  EXPECT_EQ(back[1].points[0].label, 3);
}

TEST(CurveFiducialRegistrationFilter, ThePapersAlgorithmsStartFromTheLabelsOrFromTheRobustSolver)
{
  const cfr::RigidTransform truth = SomePose();
  for (const cfr::Algorithm algorithm : { cfr::Algorithm::PaperDistance, cfr::Algorithm::PaperJoint })
  {
    for (const bool labelled : { true, false })
    {
      auto registration = itk::CurveFiducialRegistrationFilter::New();
      registration->SetCandidates(SimulatedCandidates(truth, labelled));
      cfr::SolverOptions options;
      options.algorithm = algorithm;
      registration->SetSolverOptions(options);
      registration->Update();
      const cfr::PoseResult & r = registration->GetResult();
      EXPECT_TRUE(r.Succeeded()) << cfr::ToString(algorithm) << (labelled ? " labelled: " : " unlabelled: ")
                                 << r.message;
      EXPECT_LT(PoseError(r.deviceFromImage, truth), 1e-5) << cfr::ToString(algorithm);
    }
  }
}

TEST(CurveFiducialRegistrationFilter, AFailedLabelledStartIsRetriedFromTheRobustStart)
{
  const cfr::RigidTransform          truth = SomePose();
  itk::FiducialCandidateSet::Pointer candidates = SimulatedCandidates(truth, true);
  // Wrong labels: fiducials 1 and 2 swapped in every slice; Horn on them starts far off.
  for (itk::FiducialCandidateSlice & s : candidates->GetSlices())
  {
    for (itk::FiducialCandidate & c : s.candidates)
    {
      c.label = c.label == 1 ? 2 : (c.label == 2 ? 1 : c.label);
    }
  }
  auto registration = itk::CurveFiducialRegistrationFilter::New();
  registration->SetCandidates(candidates);
  cfr::SolverOptions options;
  options.algorithm = cfr::Algorithm::PaperJoint;
  registration->SetSolverOptions(options);
  registration->Update();
  const cfr::PoseResult & r = registration->GetResult();
  EXPECT_TRUE(r.Succeeded()) << r.message;
  EXPECT_NE(r.message.find("from the robust start"), std::string::npos) << r.message;
  EXPECT_LT(PoseError(r.deviceFromImage, truth), 1e-5);

  // Without the choice the given start is used as it is, and no second attempt is made.
  registration->SetChooseStartingPoint(false);
  options.start = cfr::StartingPoint::MidLengthHorn;
  registration->SetSolverOptions(options);
  try
  {
    registration->Update();
    EXPECT_FALSE(registration->GetResult().Succeeded() &&
                 PoseError(registration->GetResult().deviceFromImage, truth) < 1e-5)
      << "wrong labels cannot give the true pose from their own start";
  }
  catch (const itk::CurveFiducialRegistrationException & e)
  {
    EXPECT_EQ(registration->GetTransform(), nullptr);
  }
  EXPECT_EQ(registration->GetResult().message.find("from the robust start"), std::string::npos);
}

TEST(CurveFiducialRegistrationFilter, NoCandidatesThrowsAndLeavesNoTransform)
{
  auto registration = itk::CurveFiducialRegistrationFilter::New();
  auto empty = itk::FiducialCandidateSet::New();
  empty->SetObservations(std::vector<cfr::SliceObservation>(3));
  registration->SetCandidates(empty);
  EXPECT_THROW(registration->Update(), itk::CurveFiducialRegistrationException);
  EXPECT_EQ(registration->GetResult().status, cfr::PoseStatus::UnderDetermined);
  EXPECT_EQ(registration->GetTransform(), nullptr);
}
