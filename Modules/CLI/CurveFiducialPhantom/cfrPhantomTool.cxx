/*=========================================================================
 *  CurveFiducialRegistration — command-line tool support.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrPhantomTool.h"

#include "cfrPatternFile.h"
#include "cfrPointsFile.h"
#include "cfrProgressReporter.h"
#include "cfrRegistrationReport.h"
#include "itkCurveFiducialImageFile.h"
#include "itkCurveFiducialPhantomGenerator.h"
#include "itkSlicePlane.h"

#include <filesystem>
#include <iostream>
#include <random>
#include <sys/stat.h>

namespace cfr
{
namespace cli
{
namespace
{
constexpr double Pi = 3.14159265358979323846;

bool
HasVolumeExtension(const std::string & path)
{
  for (const std::string e : { ".nrrd", ".nhdr", ".nii", ".nii.gz", ".mha", ".mhd" })
  {
    if (path.size() >= e.size() && path.compare(path.size() - e.size(), e.size(), e) == 0)
    {
      return true;
    }
  }
  return false;
}

Matrix3
RotationFromDegrees(const std::vector<double> & angles)
{
  return (Eigen::AngleAxisd(angles[2] * Pi / 180, Vector3::UnitZ()) *
          Eigen::AngleAxisd(angles[1] * Pi / 180, Vector3::UnitY()) *
          Eigen::AngleAxisd(angles[0] * Pi / 180, Vector3::UnitX()))
    .toRotationMatrix();
}

std::vector<double>
Numbers(const Arguments & args, const std::string & name, std::size_t count, const std::string & flag)
{
  const std::vector<double> v = args.GetNumbers(name);
  if (v.size() != count)
  {
    throw ToolError(ExitBadArguments,
                    "--" + flag + " needs " + std::to_string(count) + " numbers separated by commas, not \"" +
                      args.GetString(name) + "\"");
  }
  return v;
}

// ---- The steps of a run, in order -------------------------------------------------------

FiducialPattern
PhantomPattern(const Arguments & args)
{
  try
  {
    return LoadPattern(args.GetString("pattern"));
  }
  catch (const PatternError & e)
  {
    throw ToolError(ExitBadArguments, std::string("--pattern: ") + e.what());
  }
}

RigidTransform
PhantomPose(const Arguments & args)
{
  RigidTransform imageFromDevice;
  imageFromDevice.R = RotationFromDegrees(Numbers(args, "rotation", 3, "rotation"));
  const std::vector<double> b = Numbers(args, "translation", 3, "translation");
  imageFromDevice.b = Vector3(b[0], b[1], b[2]);
  return imageFromDevice;
}

// The generator as the arguments describe it; the grid checked first.
itk::CurveFiducialPhantomGenerator::Pointer
MakeGenerator(const Arguments & args, const FiducialPattern & pattern, const RigidTransform & imageFromDevice)
{
  const std::vector<double> size = Numbers(args, "size", 3, "size");
  const std::vector<double> spacing = Numbers(args, "spacing", 3, "spacing");
  for (int i = 0; i < 3; ++i)
  {
    if (size[i] < 1 || size[i] > 2048 || size[i] != std::floor(size[i]))
    {
      throw ToolError(ExitBadArguments, "--size needs three whole numbers of voxels in [1, 2048]");
    }
    if (!(spacing[i] > 0))
    {
      throw ToolError(ExitBadArguments, "--spacing needs three positive numbers (mm)");
    }
  }
  auto generator = itk::CurveFiducialPhantomGenerator::New();
  generator->SetPattern(pattern);
  generator->SetImageFromDevice(imageFromDevice);
  generator->SetModality(args.GetString("modality") == "MR" ? itk::CurveFiducialPhantomGenerator::Modality::MR
                                                            : itk::CurveFiducialPhantomGenerator::Modality::CT);
  generator->SetSize(
    { { static_cast<unsigned int>(size[0]), static_cast<unsigned int>(size[1]), static_cast<unsigned int>(size[2]) } });
  generator->SetSpacing(Vector3(spacing[0], spacing[1], spacing[2]));
  generator->SetDirection(Eigen::AngleAxisd(args.GetDouble("tilt") * Pi / 180, Vector3::UnitX()).toRotationMatrix());
  generator->SetSliceThickness(args.GetDouble("sliceThickness"));
  if (args.GetDouble("noise") >= 0)
  {
    generator->SetNoiseSigma(args.GetDouble("noise"));
  }
  generator->SetTissue(args.GetBool("tissue"));
  generator->SetNumberOfBones(static_cast<unsigned int>(args.GetInt("bones")));
  generator->SetNumberOfCalcifications(static_cast<unsigned int>(args.GetInt("calcifications")));
  generator->SetNumberOfAirBubbles(static_cast<unsigned int>(args.GetInt("airBubbles")));
  generator->SetNumberOfStreakSources(static_cast<unsigned int>(args.GetInt("streaks")));
  generator->SetFiducials(!args.GetBool("noFiducials"));
  generator->SetSeed(static_cast<unsigned int>(args.GetInt("seed")));
  return generator;
}

// The exact crossings of every slice, with in-plane noise of --pointsNoise: what a perfect detector would find.
std::vector<SliceObservation>
TruthPoints(const Arguments & args, const itk::CurveFiducialImageType * image, const FiducialPattern & pattern,
            const RigidTransform & imageFromDevice)
{
  std::mt19937_64                  rng(static_cast<unsigned long>(args.GetInt("seed")));
  std::normal_distribution<double> gauss(0.0, 1.0);
  const double                     sigma = args.GetDouble("pointsNoise");
  std::vector<SliceObservation>    slices;
  const auto depth = static_cast<itk::IndexValueType>(image->GetLargestPossibleRegion().GetSize()[2]);
  for (itk::IndexValueType k = 0; k < depth; ++k)
  {
    SliceObservation slice;
    slice.plane = itk::SlicePlane(image, k);
    for (const Crossing & c : ComputeCrossings(pattern, imageFromDevice.Inverse(), slice.plane))
    {
      ObservedPoint point;
      // Drawn v first: the order gcc gave the two draws of one expression (unspecified in C++),
      // so a --seed gives the same points with any compiler and as before.
      const double dv = gauss(rng), du = gauss(rng);
      point.position = c.imagePoint + sigma * (du * slice.plane.u + dv * slice.plane.v);
      point.label = c.fiducial;
      slice.points.push_back(point);
    }
    if (!slice.points.empty())
    {
      slices.push_back(slice);
    }
  }
  return slices;
}

// The folders the outputs go into, created when missing (as `mkdir -p` would).
void
CreateOutputFolders(const Arguments & args)
{
  for (const char * name : { "output", "outputVolume", "truthTransform", "truthJson", "truthPoints" })
  {
    const std::filesystem::path parent = std::filesystem::path(args.GetString(name)).lexically_normal().parent_path();
    std::error_code             ec;
    if (!args.Has(name) || parent.empty() || std::filesystem::is_directory(parent, ec))
    {
      continue;
    }
    std::filesystem::create_directories(parent, ec);
    if (ec || !std::filesystem::is_directory(parent))
    {
      throw ToolError(ExitOutputFailed,
                      "--" + std::string(name) + " " + args.GetString(name) + ": cannot create its folder " +
                        parent.string() + (ec ? ": " + ec.message() : std::string()) + " (choose a writable place)");
    }
  }
}

// The volume (a volume file or a DICOM series, by the name) and the truth files asked for.
void
WritePhantom(const Arguments & args, const itk::CurveFiducialImageType * image,
             const itk::CurveFiducialPhantomGenerator * generator)
{
  const std::string output = args.GetString("output");
  const std::string volume = args.GetString("outputVolume"); // 3D Slicer's image node
  CreateOutputFolders(args);
  try
  {
    if (HasVolumeExtension(output))
    {
      itk::WriteCurveFiducialImage(image, output);
    }
    else if (!output.empty())
    {
      itk::DicomWriteOptions options;
      options.modality = args.GetString("modality");
      itk::WriteDicomSeries(image, output, options);
    }
    if (!volume.empty())
    {
      itk::WriteCurveFiducialImage(image, volume);
    }
    if (args.Has("truthJson") || args.Has("truthTransform"))
    {
      const std::string json =
        args.Has("truthJson") ? args.GetString("truthJson") : (output.empty() ? volume : output) + ".truth.json";
      generator->WriteTruth(json, args.GetString("truthTransform"));
    }
    if (args.Has("truthPoints"))
    {
      WritePointsFile(TruthPoints(args, image, generator->GetPattern(), generator->GetImageFromDevice()),
                      generator->GetPattern(),
                      args.GetString("truthPoints"));
    }
  }
  catch (const itk::ExceptionObject & e)
  {
    throw ToolError(ExitOutputFailed, (output.empty() ? volume : output) + ": " + e.GetDescription());
  }
  catch (const std::runtime_error & e)
  {
    throw ToolError(ExitOutputFailed, e.what());
  }
}

void
PrintPhantomSummary(const Arguments & args, const FiducialPattern & pattern, const RigidTransform & imageFromDevice)
{
  std::cout << "CurveFiducialPhantom: pattern " << pattern.GetName() << ", image_from_device "
            << DescribeRigidTransform(imageFromDevice);
  for (const char * name : { "output", "outputVolume", "truthTransform", "truthJson", "truthPoints" })
  {
    if (args.Has(name))
    {
      std::cout << "\n  " << name << " " << args.GetString(name);
    }
  }
  std::cout << std::endl;
}

// The table's groups, one function each, in the order --help and Slicer show them.
// Frame: the pattern and its true pose.
void
AddFrameGroup(ParameterTable & t)
{
  Parameter p;
  t.AddGroup("Frame", "The pattern and its true pose: x_image = R x_device + b.");
  p = { "pattern",
        "pattern",
        'p',
        ParameterType::String,
        "",
        "Pattern",
        "A built-in name (" + FiducialPattern::BuiltInNamesText() + ") or a pattern file." };
  p.defaultValue = "paper";
  t.Add(p);
  p = { "rotation",
        "rotation",
        0,
        ParameterType::FloatVector,
        "",
        "Rotation (degrees)",
        "image_from_device's rotation: angles about x, y, z in degrees, R = Rz Ry Rx." };
  p.defaultValue = "10,0,30";
  t.Add(p);
  p = { "translation",
        "translation",
        0,
        ParameterType::FloatVector,
        "",
        "Translation (mm)",
        "image_from_device's translation b, LPS mm." };
  p.defaultValue = "0,0,0";
  t.Add(p);
}

// Image, the scanner's part: the grid, the slices and the noise.
void
AddScannerRows(ParameterTable & t)
{
  Parameter p;
  p = {
    "modality", "modality", 'm', ParameterType::StringEnumeration, "", "Modality", "CT (Hounsfield units) or MR-like."
  };
  p.defaultValue = "CT";
  p.elements = { "CT", "MR" };
  t.Add(p);
  p = { "size", "size", 0, ParameterType::FloatVector, "", "Size (voxels)", "Voxels along the index axes i,j,k." };
  p.defaultValue = "112,112,48";
  t.Add(p);
  p = { "spacing", "spacing", 0, ParameterType::FloatVector, "", "Spacing (mm)", "Voxel spacing along i,j,k." };
  p.defaultValue = "0.7,0.7,1.5";
  t.Add(p);
  p = { "tilt",
        "tilt",
        0,
        ParameterType::Float,
        "",
        "Oblique tilt (degrees)",
        "Tilt of the slices about the image's i axis (an oblique acquisition)." };
  p.defaultValue = "0";
  p.hasMinimum = p.hasMaximum = true;
  p.minimum = -60;
  p.maximum = 60;
  t.Add(p);
  p = { "sliceThickness",       "sliceThickness",         0, ParameterType::Float, "",
        "Slice thickness (mm)", "0: the spacing along k." };
  p.defaultValue = "0";
  p.hasMinimum = true;
  t.Add(p);
  p = { "noise",
        "noise",
        'n',
        ParameterType::Float,
        "",
        "Noise",
        "Gaussian image noise (HU for CT); a negative value keeps the modality's default." };
  p.defaultValue = "-1";
  t.Add(p);
}

// Image, the scene's part: what it holds besides the frame (tissue, distractors, metal), its seed.
void
AddSceneRows(ParameterTable & t)
{
  Parameter p;
  t.Add({ "tissue",
          "tissue",
          0,
          ParameterType::Boolean,
          "",
          "Body and distractors",
          "Add a soft-tissue body with bone-like, calcification and air distractors." });
  for (const char * kind : { "bones", "calcifications", "airBubbles" })
  {
    p = { kind,
          kind,
          0,
          ParameterType::Integer,
          "",
          std::string("Number of ") + kind,
          std::string("With --tissue: how many ") + kind + " (bright or dark blobs that are not fiducials)." };
    p.defaultValue = std::string(kind) == "bones" ? "3" : (std::string(kind) == "calcifications" ? "2" : "3");
    p.hasMinimum = p.hasMaximum = true;
    p.minimum = 0;
    p.maximum = 50;
    t.Add(p);
  }
  p = { "streaks",
        "streaks",
        0,
        ParameterType::Integer,
        "",
        "Metal streak sources",
        "CT: how many small metal pieces (dental fillings, pins) in the first third of the slices, each casting bright "
        "and dark streaks across its slices; with or without --tissue. MR: voids without streaks." };
  p.defaultValue = "0";
  p.hasMinimum = p.hasMaximum = true;
  p.minimum = 0;
  p.maximum = 20;
  t.Add(p);
  t.Add({ "noFiducials",
          "noFiducials",
          0,
          ParameterType::Boolean,
          "",
          "Without the fiducials",
          "Leave the fiducial tubes out and render the rest as it would be (device body, tissue, distractors, streaks, "
          "noise): a scene without the frame's markers, to which a registration must answer \"no frame found\"." });
  p = { "seed", "seed", 0, ParameterType::Integer, "", "Seed", "The noise and distractors' random seed." };
  p.defaultValue = "1";
  p.hasMinimum = true;
  t.Add(p);
}

// Image: the scanner's grid and contrast, and the scene.
void
AddImageGroup(ParameterTable & t)
{
  t.AddGroup("Image", "The scanner's grid and contrast.");
  AddScannerRows(t);
  AddSceneRows(t);
}

// Output: the phantom and its truth.
void
AddOutputGroup(ParameterTable & t)
{
  Parameter p;
  t.AddGroup("Output", "The phantom and its truth.");
  t.Add({ "output",
          "output",
          'o',
          ParameterType::Directory,
          "output",
          "Output",
          "A DICOM directory (created; must not exist), or a volume file (.nrrd, .nii, .nii.gz, .mha). Missing "
          "folders on its path are created, as for the other outputs." });
  t.Add({ "outputVolume",
          "outputVolume",
          0,
          ParameterType::Image,
          "output",
          "Phantom volume",
          "The phantom as a volume file (.nrrd, .nii, .nii.gz, .mha): in 3D Slicer, the volume node it loads into the "
          "scene." });
  p = { "truthTransform",
        "truthTransform",
        0,
        ParameterType::Transform,
        "output",
        "True transform",
        "image_from_device as an ITK transform file (= image_from_robot without a calibration): in 3D Slicer, the "
        "transform node to compare a registration with." };
  p.fileExtensions = ".tfm,.h5,.mat,.txt";
  t.Add(p);
  p = {
    "truthJson", "truthJson", 0, ParameterType::File, "output", "Truth (JSON)", "The pattern, grid and pose as JSON."
  };
  p.fileExtensions = ".json";
  t.Add(p);
  p = { "truthPoints",
        "truthPoints",
        0,
        ParameterType::File,
        "output",
        "True crossings",
        "The exact crossings of every slice with the frame, as a points file (CSV, labelled)." };
  p.fileExtensions = ".csv";
  t.Add(p);
  p = { "pointsNoise",
        "pointsNoise",
        0,
        ParameterType::Float,
        "",
        "Crossing noise (mm)",
        "Gaussian noise added to --truthPoints, per axis in the slice plane." };
  p.defaultValue = "0";
  p.hasMinimum = true;
  t.Add(p);
}

} // namespace

ParameterTable
PhantomParameters()
{
  ParameterTable t;
  t.executable = "CurveFiducialPhantom";
  t.title = "Curve Fiducial Phantom";
  t.category = "Registration.Curve Fiducial Registration";
  t.description = "Renders a CT or MR phantom of a fiducial frame at a known pose, writes it as a DICOM series or a "
                  "volume file, and writes the truth (JSON, the image_from_device ITK transform, the exact crossings "
                  "as a points file).";
  t.acknowledgements = "Test data for CurveFiducialRegistration.";
  AddFrameGroup(t);
  AddImageGroup(t);
  AddOutputGroup(t);
  ProgressReporter::AddParameters(t);
  return t;
}

int
RunPhantomTool(int argc, const char * const * argv)
{
  return RunTool(
    PhantomParameters(),
    argc,
    argv,
    [](const Arguments & args) -> int {
      if (args.GetString("output").empty() && args.GetString("outputVolume").empty())
      {
        throw ToolError(ExitBadArguments,
                        "--output is required: a DICOM directory to create or a volume file (or "
                        "--outputVolume, a volume file)");
      }
      if (args.Has("outputVolume") && !HasVolumeExtension(args.GetString("outputVolume")))
      {
        throw ToolError(ExitBadArguments,
                        "--outputVolume " + args.GetString("outputVolume") +
                          ": the file name must end in .nrrd, .nhdr, .nii, .nii.gz, .mha or .mhd");
      }
      const FiducialPattern pattern = PhantomPattern(args);
      const RigidTransform  imageFromDevice = PhantomPose(args);
      auto                  generator = MakeGenerator(args, pattern, imageFromDevice);

      ProgressReporter progress(ProgressReporter::ModeFromString(args.GetString("progress")),
                                { { "Phantom", 4 }, { "Writing", 1 } });
      progress.StartStage("Phantom", "Rendering the phantom");
      itk::CurveFiducialImageType::Pointer image = generator->Generate();
      progress.EndStage();
      progress.StartStage("Writing", "Writing the phantom and its truth");
      WritePhantom(args, image, generator);
      progress.EndStage();
      PrintPhantomSummary(args, pattern, imageFromDevice);
      return ExitSuccess;
    },
    true);
}

} // namespace cli
} // namespace cfr
