/*=========================================================================
 *  CurveFiducialRegistration — command-line tool support.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef cfrFileOutputs_h
#define cfrFileOutputs_h

#include "cfrRegistrationOutput.h"
#include "itkResampleIntoRobotFrameImageFilter.h"
#include "itkStreamedImageFileWriter.h"

namespace cfr
{
namespace cli
{
/** \class FileOutput
 * \brief An output that is one file, named by one parameter of the "Output" group.
 * \ingroup CurveFiducialRegistration */
class FileOutput : public RegistrationOutput
{
public:
  std::pair<std::string, std::string>
  Group() const override;
  void
  Read(const Arguments & args, const RunInputs & inputs) override;
  bool
  IsRequested() const override
  {
    return !m_Path.empty();
  }
  std::vector<File>
  Files() const override;
  const std::string &
  GetPath() const
  {
    return m_Path;
  }

protected:
  FileOutput(std::string name, std::string flag, std::vector<std::string> extensions);
  std::string              m_Name, m_Flag; // the parameter's name and its flag, "--report"
  std::vector<std::string> m_Extensions;
  std::string              m_Path;
};

/** \class TransformFileOutput
 * \brief image_from_robot as an ITK transform file (--outputTransform).
 * \ingroup CurveFiducialRegistration */
class TransformFileOutput : public FileOutput
{
public:
  TransformFileOutput();
  void
  AddParameters(ParameterTable & table) const override;
  void
  Write(Outcome & outcome, OutputFiles & files) const override;
  std::string
  Noun() const override
  {
    return "the transform";
  }
  double
  ProgressShare() const override
  {
    return 0.2;
  }
};

/** \class ReportOutput
 * \brief The JSON report (--report), written after the other files: it lists them.
 * \ingroup CurveFiducialRegistration */
class ReportOutput : public FileOutput
{
public:
  ReportOutput();
  void
  AddParameters(ParameterTable & table) const override;
  void
  Write(Outcome & outcome, OutputFiles & files) const override;
  std::string
  Noun() const override
  {
    return "the report";
  }
  Stage
  WhenMade() const override
  {
    return Stage::AfterTheFiles;
  }
  bool
  ForAmbiguousResult() const override
  {
    return true;
  }
};

/** \class QCPictureOutput
 * \brief The PNG montage of the slices used (--qcPicture).
 * \ingroup CurveFiducialRegistration */
class QCPictureOutput : public FileOutput
{
public:
  QCPictureOutput();
  void
  AddParameters(ParameterTable & table) const override;
  void
  Write(Outcome & outcome, OutputFiles & files) const override;
  std::string
  Noun() const override
  {
    return "the QC picture";
  }
  bool
  ForAmbiguousResult() const override
  {
    return true;
  }
  bool
  NeedsImage() const override
  {
    return IsRequested();
  }
};

/** What --outputVolume covers (--resampleRegion). */
enum class ResampleRegion
{
  Input,
  Frame,
  Roi
};

/** \class ResampledVolumeOutput
 * \brief The input resampled into robot coordinates (--outputVolume and its --resample*,
 * --volumeCompression options).
 * \ingroup CurveFiducialRegistration */
class ResampledVolumeOutput : public FileOutput
{
public:
  using GridAxes = itk::ResampleIntoRobotFrameImageFilterEnums::GridAxes;
  ResampledVolumeOutput();
  void
  AddParameters(ParameterTable & table) const override;
  void
  Read(const Arguments & args, const RunInputs & inputs) override;
  void
  Check(const RunInputs & inputs) const override;
  void
  Write(Outcome & outcome, OutputFiles & files) const override;
  std::string
  Noun() const override
  {
    return "the resampled volume";
  }
  bool
  NeedsImage() const override
  {
    return IsRequested();
  }
  double
  ProgressShare() const override
  {
    return 0.4;
  }
  double
  GetSpacing() const
  {
    return m_Spacing; ///< 0: the input's
  }
  ResampleRegion
  GetRegion() const
  {
    return m_Region;
  }
  GridAxes
  GetGridAxes() const
  {
    return m_Grid;
  }
  /** The options' names as given: "frame", "robot". */
  static const char *
  ToString(ResampleRegion region);
  static const char *
  ToString(GridAxes grid);

private:
  template <typename TImage>
  void
  WriteImage(const TImage * image, Outcome & outcome, const std::string & path) const;

  double                 m_Spacing = 0;
  ResampleRegion         m_Region = ResampleRegion::Input;
  GridAxes               m_Grid = GridAxes::Input;
  itk::VolumeCompression m_Compression = itk::VolumeCompression::None;
  OrientedBox            m_RegionOfInterest; // the --roi box, for --resampleRegion roi
};

} // namespace cli
} // namespace cfr

#endif
