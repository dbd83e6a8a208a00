/*=========================================================================
 *  CurveFiducialRegistration — command-line tool support.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrFileOutputs.h"

#include "itkCurveFiducialPixelTypes.h"
#include "itkCurveFiducialQCPicture.h"
#include "itkCurveFiducialTransformFile.h"

namespace cfr
{
namespace cli
{
namespace
{
constexpr EnumNames<ResampleRegion, 3> RegionNames{
  { { ResampleRegion::Input, "input" }, { ResampleRegion::Frame, "frame" }, { ResampleRegion::Roi, "roi" } }
};
constexpr EnumNames<ResampledVolumeOutput::GridAxes, 2> GridNames{
  { { ResampledVolumeOutput::GridAxes::Input, "input" }, { ResampledVolumeOutput::GridAxes::Robot, "robot" } }
};
constexpr EnumNames<itk::VolumeCompression, 3> CompressionNames{ { { itk::VolumeCompression::None, "none" },
                                                                   { itk::VolumeCompression::Fast, "fast" },
                                                                   { itk::VolumeCompression::Small, "small" } } };

// A StringEnumeration row's choices, from the enumeration's names; the parser accepts no other.
template <typename TEnum, std::size_t N>
std::vector<std::string>
Elements(const EnumNames<TEnum, N> & names)
{
  std::vector<std::string> elements;
  for (const EnumName<TEnum> & e : names)
  {
    elements.push_back(e.name);
  }
  return elements;
}

template <typename TEnum, std::size_t N>
TEnum
GetEnum(const Arguments & args, const std::string & name, const EnumNames<TEnum, N> & names)
{
  const std::optional<TEnum> value = ValueOf(names, args.GetString(name));
  if (!value)
  {
    throw std::logic_error("--" + name + ": a value the parser lets through and the table does not name");
  }
  return *value;
}
} // namespace

FileOutput::FileOutput(std::string name, std::string flag, std::vector<std::string> extensions)
  : m_Name(std::move(name))
  , m_Flag(std::move(flag))
  , m_Extensions(std::move(extensions))
{}

std::pair<std::string, std::string>
FileOutput::Group() const
{
  return { "Output",
           "What is written; nothing is written when the registration fails, only the report and the QC "
           "picture when it is ambiguous." };
}

void
FileOutput::Read(const Arguments & args, const RunInputs &)
{
  m_Path = args.GetString(m_Name);
}

std::vector<RegistrationOutput::File>
FileOutput::Files() const
{
  if (!IsRequested())
  {
    return {};
  }
  return { { m_Flag, m_Path, m_Extensions } };
}

TransformFileOutput::TransformFileOutput()
  : FileOutput("outputTransform", "--outputTransform", { ".tfm", ".txt", ".h5", ".mat" })
{}

void
TransformFileOutput::AddParameters(ParameterTable & t) const
{
  Parameter p = { "outputTransform",
                  "outputTransform",
                  'o',
                  ParameterType::Transform,
                  "output",
                  "Output transform",
                  "image_from_robot as an ITK transform file (.tfm, .h5, .mat): resamples the image into robot "
                  "coordinates, and is what 3D Slicer expects." };
  p.fileExtensions = ".tfm,.h5,.mat,.txt";
  p.reference = "inputVolume";
  t.Add(p);
}

void
TransformFileOutput::Write(Outcome & outcome, OutputFiles & files) const
{
  itk::WriteRigidTransformFile(outcome.imageFromRobot, files.Temporary(m_Path));
  outcome.context.outputs.emplace_back("transform", m_Path);
  outcome.context.outputs.emplace_back("transform_direction", "image_from_robot");
}

ReportOutput::ReportOutput()
  : FileOutput("outputReport", "--report", { ".json" })
{}

void
ReportOutput::AddParameters(ParameterTable & t) const
{
  Parameter p = { "outputReport",
                  "report",
                  'r',
                  ParameterType::File,
                  "output",
                  "Report",
                  "The JSON report (schema curve-fiducial-registration-report/1, docs/report-schema.md)." };
  p.fileExtensions = ".json";
  t.Add(p);
}

void
ReportOutput::Write(Outcome & outcome, OutputFiles & files) const
{
  outcome.context.outputs.emplace_back("report", m_Path);
  WriteRegistrationReport(outcome.pattern, outcome.slices, outcome.result, outcome.context, files.Temporary(m_Path));
}

QCPictureOutput::QCPictureOutput()
  : FileOutput("qcPicture", "--qcPicture", { ".png" })
{}

void
QCPictureOutput::AddParameters(ParameterTable & t) const
{
  Parameter p = { "qcPicture",
                  "qcPicture",
                  'q',
                  ParameterType::File,
                  "output",
                  "QC picture",
                  "A PNG montage of the slices used: the image, the detected centroids, the registered frame's "
                  "predicted crossings, labelled, and the rejected blobs. Check it before trusting the transform." };
  p.fileExtensions = ".png";
  t.Add(p);
}

void
QCPictureOutput::Write(Outcome & outcome, OutputFiles & files) const
{
  const RegistrationContext & context = outcome.context;
  itk::CurveFiducialQCOptions qc;
  for (std::size_t k = 0; k < outcome.slices.size(); ++k)
  {
    qc.sliceNames.push_back(k < context.sliceIds.size()
                              ? context.sliceIds[k]
                              : std::to_string(k < context.sliceIndices.size() ? context.sliceIndices[k] : int(k)));
  }
  auto picture = itk::RenderCurveFiducialQCPicture(outcome.image, outcome.pattern, outcome.slices, outcome.result, qc);
  itk::WriteCurveFiducialQCPicture(picture, files.Temporary(m_Path));
  outcome.context.qcPictures.push_back(m_Path);
}

ResampledVolumeOutput::ResampledVolumeOutput()
  : FileOutput("outputVolume", "--outputVolume", { ".nrrd", ".nhdr", ".nii", ".nii.gz", ".mha", ".mhd" })
{}

void
ResampledVolumeOutput::AddParameters(ParameterTable & t) const
{
  Parameter p = { "outputVolume",
                  "outputVolume",
                  0,
                  ParameterType::Image,
                  "output",
                  "Volume in robot coordinates",
                  "The input resampled onto a grid in robot coordinates." };
  p.reference = "inputVolume";
  t.Add(p);
  p = { "resampleSpacing",
        "resampleSpacing",
        0,
        ParameterType::Float,
        "",
        "Resampled spacing (mm)",
        "An isotropic spacing for --outputVolume (interpolated); 0 keeps the input's spacing (--resampleGrid input: "
        "the input's own voxels, copied; robot: each robot axis that of the image axis nearest it)." };
  p.defaultValue = "0";
  p.hasMinimum = true;
  p.minimum = 0;
  p.hasMaximum = true;
  p.maximum = 10;
  p.step = 0.1;
  t.Add(p);
  p = { "resampleRegion",
        "resampleRegion",
        0,
        ParameterType::StringEnumeration,
        "",
        "Resampled region",
        "What --outputVolume covers: input, the whole input (its footprint in robot coordinates); frame, the box "
        "of the frame's fiducials and 10 mm around them; roi, the --roi box." };
  p.defaultValue = "input";
  p.elements = Elements(RegionNames);
  t.Add(p);
  p = { "resampleGrid",
        "resampleGrid",
        0,
        ParameterType::StringEnumeration,
        "",
        "Resampled grid",
        "The grid of --outputVolume: input (the default), the input's own voxels placed in robot coordinates, "
        "copied without interpolation: the same size, spacing and values, its axes turned with the frame (what "
        "3D Slicer does when it hardens a transform); robot, a grid along the robot's axes (index axes = robot "
        "axes), each voxel interpolated: the bounding box of the turned input, several times its voxels when "
        "the frame is turned." };
  p.defaultValue = "input";
  p.elements = Elements(GridNames);
  t.Add(p);
  p = { "volumeCompression",
        "volumeCompression",
        0,
        ParameterType::StringEnumeration,
        "",
        "Volume compression",
        "How --outputVolume is compressed: none (fastest, the default), fast (gzip level 1: a fraction of the "
        "resampling's time), small (gzip level 6: several times the resampling's time for a few per cent "
        "less on noisy CT)." };
  p.defaultValue = "none";
  p.elements = Elements(CompressionNames);
  t.Add(p);
}

void
ResampledVolumeOutput::Read(const Arguments & args, const RunInputs & inputs)
{
  FileOutput::Read(args, inputs);
  m_Spacing = args.GetDouble("resampleSpacing");
  m_Region = GetEnum(args, "resampleRegion", RegionNames);
  m_Grid = GetEnum(args, "resampleGrid", GridNames);
  m_Compression = GetEnum(args, "volumeCompression", CompressionNames);
  m_RegionOfInterest = inputs.region;
  if (m_Region == ResampleRegion::Roi && !inputs.hasRegion)
  {
    throw ToolError(ExitBadArguments,
                    "--resampleRegion roi needs --roi (the region of interest to clip the volume to)");
  }
}

void
ResampledVolumeOutput::Check(const RunInputs & inputs) const
{
  if (IsRequested() && inputs.input.empty())
  {
    throw ToolError(ExitBadArguments, "--outputVolume needs an image input (--input), not a points file");
  }
}

const char *
ResampledVolumeOutput::ToString(ResampleRegion region)
{
  return NameOf(RegionNames, region);
}

const char *
ResampledVolumeOutput::ToString(GridAxes grid)
{
  return NameOf(GridNames, grid);
}

void
ResampledVolumeOutput::Write(Outcome & outcome, OutputFiles & files) const
{
  const std::string temporary = files.Temporary(m_Path);
  itk::VisitCurveFiducialImage(outcome.image, [&](const auto * image) { this->WriteImage(image, outcome, temporary); });
  outcome.context.outputs.emplace_back("resampled_volume", m_Path);
}

// The input put into robot coordinates, the filter's transform as it is, in the input's
// pixel type: by default its own voxels copied onto its own axes moved (--resampleGrid).
template <typename TImage>
void
ResampledVolumeOutput::WriteImage(const TImage * image, Outcome & outcome, const std::string & path) const
{
  using Resampler = itk::ResampleIntoRobotFrameImageFilter<TImage>;
  auto resampler = Resampler::New();
  resampler->SetInput(image);
  resampler->SetTransformInput(outcome.transformOutput);
  resampler->SetGridAxes(m_Grid);
  resampler->SetIsotropicSpacing(m_Spacing);
  if (m_Region != ResampleRegion::Input)
  {
    const auto box = m_Region == ResampleRegion::Frame
                       ? itk::FrameBoxInRobot(outcome.pattern, outcome.context.robotFromDevice)
                       : itk::BoxInRobot(m_RegionOfInterest, outcome.imageFromRobot.Inverse());
    resampler->SetClipBox(typename Resampler::PointType(box.first.data()),
                          typename Resampler::PointType(box.second.data()));
  }
  // Slab by slab: memory holds the input and one slab of the grid, never the whole grid.
  itk::WriteImageStreamed(resampler.GetPointer(), path, m_Compression);
}

} // namespace cli
} // namespace cfr
