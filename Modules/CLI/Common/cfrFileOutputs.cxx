/*=========================================================================
 *  CurveFiducialRegistration — command-line tool support.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrFileOutputs.h"

#include "itkCurveFiducialPixelTypes.h"
#include "itkCurveFiducialQCPicture.h"
#include "itkCurveFiducialTransformFile.h"
#include "itkStreamedImageFileWriter.h"

namespace cfr
{
namespace cli
{
namespace
{
constexpr EnumNames<ResampleRegion, 3> RegionNames{
  { { ResampleRegion::Input, "input" }, { ResampleRegion::Frame, "frame" }, { ResampleRegion::Roi, "roi" } }
};
constexpr EnumNames<ResampledVolume::GridAxes, 2> GridNames{ { { ResampledVolume::GridAxes::Input, "input" },
                                                               { ResampledVolume::GridAxes::Robot, "robot" } } };
constexpr EnumNames<itk::VolumeCompression, 3>    CompressionNames{ { { itk::VolumeCompression::None, "none" },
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

// The value of a StringEnumeration row: the parser has taken it from the table's names.
template <typename TEnum, std::size_t N>
TEnum
GetEnum(const Arguments & args, const std::string & name, const EnumNames<TEnum, N> & names)
{
  return ValueOf(names, args.GetString(name)).value();
}

/** \class FileOutput
 * \brief An output that is one file, named by one row of the "Output" group.
 * \ingroup CurveFiducialRegistration */
class FileOutput : public RegistrationOutput
{
public:
  FileOutput(Parameter row, std::vector<std::string> extensions, const std::string & noun)
    : m_Row(std::move(row))
    , m_Extensions(std::move(extensions))
  {
    m_Role.group = "Output";
    m_Role.groupDescription = "What is written; when the registration is refused (no frame, does not fit, "
                              "ambiguous, search spent) only the report and the QC picture, which show why.";
    m_Role.noun = noun;
  }
  void
  AddParameters(ParameterTable & table) const override
  {
    table.Add(m_Row);
  }
  void
  Read(const Arguments & args, const RunInputs &) override
  {
    m_Path = args.GetString(m_Row.name);
  }
  bool
  IsRequested() const override
  {
    return !m_Path.empty();
  }
  std::vector<File>
  Files() const override
  {
    return IsRequested() ? std::vector<File>{ { "--" + m_Row.longFlag, m_Path, m_Extensions } } : std::vector<File>{};
  }

protected:
  Parameter                m_Row;
  std::vector<std::string> m_Extensions;
  std::string              m_Path;
};

Parameter
TransformRow()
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
  return p;
}

/** \class TransformFileOutput
 * \brief image_from_robot as an ITK transform file.
 * \ingroup CurveFiducialRegistration */
class TransformFileOutput : public FileOutput
{
public:
  TransformFileOutput()
    : FileOutput(TransformRow(), { ".tfm", ".txt", ".h5", ".mat" }, "the transform")
  {
    m_Role.progressShare = 0.2;
  }
  void
  Write(Outcome & outcome, OutputFiles & files) const override
  {
    itk::WriteRigidTransformFile(outcome.imageFromRobot, files.Temporary(m_Path));
    outcome.context.outputs.emplace_back("transform", m_Path);
    outcome.context.outputs.emplace_back("transform_direction", "image_from_robot");
  }
};

Parameter
ReportRow()
{
  Parameter p = { "outputReport",
                  "report",
                  'r',
                  ParameterType::File,
                  "output",
                  "Report",
                  "The JSON report (schema curve-fiducial-registration-report/1, docs/report-schema.md)." };
  p.fileExtensions = ".json";
  return p;
}

/** \class ReportOutput
 * \brief The JSON report, written after the other files: it lists them; on a refusal too.
 * \ingroup CurveFiducialRegistration */
class ReportOutput : public FileOutput
{
public:
  ReportOutput()
    : FileOutput(ReportRow(), { ".json" }, "the report")
  {
    m_Role.stage = Stage::AfterTheFiles;
    m_Role.onRefusal = true;
  }
  void
  Write(Outcome & outcome, OutputFiles & files) const override
  {
    outcome.context.outputs.emplace_back("report", m_Path);
    WriteRegistrationReport(outcome.pattern, outcome.slices, outcome.result, outcome.context, files.Temporary(m_Path));
  }
};

Parameter
QCPictureRow()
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
  return p;
}

/** \class QCPictureOutput
 * \brief The PNG montage of the slices used, every pose shown; on a refusal the best hypothesis,
 * titled with the refusal.
 * \ingroup CurveFiducialRegistration */
class QCPictureOutput : public FileOutput
{
public:
  QCPictureOutput()
    : FileOutput(QCPictureRow(), { ".png" }, "the QC picture")
  {
    m_Role.onRefusal = true;
    m_Role.needsImage = true;
  }
  void
  Write(Outcome & outcome, OutputFiles & files) const override
  {
    const RegistrationContext & context = outcome.context;
    itk::CurveFiducialQCOptions qc;
    for (std::size_t k = 0; k < outcome.slices.size(); ++k)
    {
      qc.sliceNames.push_back(k < context.sliceIds.size()
                                ? context.sliceIds[k]
                                : std::to_string(k < context.sliceIndices.size() ? context.sliceIndices[k] : int(k)));
    }
    if (context.refusal.exitCode != 0)
    {
      qc.title =
        "REFUSED (EXIT " + std::to_string(context.refusal.exitCode) + "): " + context.refusal.status + ", NO TRANSFORM";
    }
    auto picture =
      itk::RenderCurveFiducialQCPicture(outcome.image, outcome.pattern, outcome.slices, outcome.result, qc);
    itk::WriteCurveFiducialQCPicture(picture, files.Temporary(m_Path));
    outcome.context.qcPictures.push_back(m_Path);
  }
};

Parameter
VolumeRow()
{
  Parameter p = { "outputVolume",
                  "outputVolume",
                  0,
                  ParameterType::Image,
                  "output",
                  "Volume in robot coordinates",
                  "The input resampled onto a grid in robot coordinates." };
  p.reference = "inputVolume";
  return p;
}

/** \class ResampledVolumeOutput
 * \brief The input resampled into robot coordinates, slab by slab.
 * \ingroup CurveFiducialRegistration */
class ResampledVolumeOutput : public FileOutput
{
public:
  ResampledVolumeOutput()
    : FileOutput(VolumeRow(), { ".nrrd", ".nhdr", ".nii", ".nii.gz", ".mha", ".mhd" }, "the resampled volume")
  {
    m_Role.needsImage = true;
    m_Role.progressShare = 0.4;
  }
  void
  AddParameters(ParameterTable & t) const override;
  void
  Read(const Arguments & args, const RunInputs & inputs) override;
  void
  Check(const RunInputs & inputs) const override
  {
    if (IsRequested() && inputs.input.empty())
    {
      throw ToolError(ExitBadArguments, "--outputVolume needs an image input (--input), not a points file");
    }
  }
  void
  Write(Outcome & outcome, OutputFiles & files) const override
  {
    const std::string temporary = files.Temporary(m_Path);
    itk::VisitCurveFiducialImage(outcome.image,
                                 [&](const auto * image) { this->WriteImage(image, outcome, temporary); });
    outcome.context.outputs.emplace_back("resampled_volume", m_Path);
  }
  const ResampledVolume &
  GetVolume() const
  {
    return m_Volume;
  }

private:
  template <typename TImage>
  void
  WriteImage(const TImage * image, Outcome & outcome, const std::string & path) const;

  ResampledVolume        m_Volume;
  itk::VolumeCompression m_Compression = itk::VolumeCompression::None;
  OrientedBox            m_RegionOfInterest; // the --roi box, for --resampleRegion roi
};

void
ResampledVolumeOutput::AddParameters(ParameterTable & t) const
{
  FileOutput::AddParameters(t);
  Parameter p = {
    "resampleSpacing",
    "resampleSpacing",
    0,
    ParameterType::Float,
    "",
    "Resampled spacing (mm)",
    "An isotropic spacing for --outputVolume (interpolated); 0 keeps the input's spacing (--resampleGrid input: "
    "the input's own voxels, copied; robot: each robot axis that of the image axis nearest it)."
  };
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
  m_Volume.path = m_Path;
  m_Volume.spacing = args.GetDouble("resampleSpacing");
  m_Volume.region = GetEnum(args, "resampleRegion", RegionNames);
  m_Volume.grid = GetEnum(args, "resampleGrid", GridNames);
  m_Compression = GetEnum(args, "volumeCompression", CompressionNames);
  m_RegionOfInterest = inputs.region;
  if (m_Volume.region == ResampleRegion::Roi && !inputs.hasRegion)
  {
    throw ToolError(ExitBadArguments,
                    "--resampleRegion roi needs --roi (the region of interest to clip the volume to)");
  }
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
  resampler->SetGridAxes(m_Volume.grid);
  resampler->SetIsotropicSpacing(m_Volume.spacing);
  if (m_Volume.region != ResampleRegion::Input)
  {
    const auto box = m_Volume.region == ResampleRegion::Frame
                       ? itk::FrameBoxInRobot(outcome.pattern, outcome.context.robotFromDevice)
                       : itk::BoxInRobot(m_RegionOfInterest, outcome.imageFromRobot.Inverse());
    resampler->SetClipBox(typename Resampler::PointType(box.first.data()),
                          typename Resampler::PointType(box.second.data()));
  }
  // Slab by slab: memory holds the input and one slab of the grid, never the whole grid.
  itk::WriteImageStreamed(resampler.GetPointer(), path, m_Compression);
}
} // namespace

std::unique_ptr<RegistrationOutput>
MakeTransformFileOutput()
{
  return std::make_unique<TransformFileOutput>();
}

std::unique_ptr<RegistrationOutput>
MakeReportOutput()
{
  return std::make_unique<ReportOutput>();
}

std::unique_ptr<RegistrationOutput>
MakeResampledVolumeOutput()
{
  return std::make_unique<ResampledVolumeOutput>();
}

std::unique_ptr<RegistrationOutput>
MakeQCPictureOutput()
{
  return std::make_unique<QCPictureOutput>();
}

const ResampledVolume *
RequestedVolume(const RegistrationOutputs & outputs)
{
  const auto * volume = outputs.Find<ResampledVolumeOutput>();
  return volume && volume->IsRequested() ? &volume->GetVolume() : nullptr;
}

const char *
ResampleRegionName(ResampleRegion region)
{
  return NameOf(RegionNames, region);
}

const char *
GridAxesName(ResampledVolume::GridAxes grid)
{
  return NameOf(GridNames, grid);
}

} // namespace cli
} // namespace cfr
