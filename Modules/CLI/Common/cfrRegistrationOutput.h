/*=========================================================================
 *  CurveFiducialRegistration — command-line tool support.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef cfrRegistrationOutput_h
#define cfrRegistrationOutput_h

#include "cfrCommandLine.h"
#include "cfrEnumNames.h"
#include "cfrProgressReporter.h"
#include "cfrRegistrationReport.h"
#include "itkCurveFiducialRegistrationFilter.h"
#include "itkImageBase.h"

#include <chrono>
#include <memory>

namespace cfr
{
namespace cli
{
// The image stays in the pixel type it was read in (short, unsigned short or float):
// every image stage is instantiated for each (itkCurveFiducialPixelTypes.h).
using ImagePointer = itk::ImageBase<3>::Pointer;
using CandidateRegistration = itk::CurveFiducialRegistrationFilter;

/** What a successful run produced. */
struct Outcome
{
  FiducialPattern                                        pattern;
  std::vector<SliceObservation>                          slices;
  PoseResult                                             result;
  RegistrationContext                                    context;
  ImagePointer                                           image;        // null for a points input
  itk::ProcessObject::Pointer                            registration; // the resampling is its pipeline's next stage
  RigidTransform                                         imageFromRobot;
  CandidateRegistration::DecoratedTransformType::Pointer transformOutput; // the same, decorated
};

/** The run's inputs, as the outputs check their arguments against them. */
struct RunInputs
{
  std::string input, seriesUID, points, patternSource, robotFromDeviceFile;
  bool        hasRegion = false;
  OrientedBox region;
};

/** \class OutputFiles
 * \brief The outputs' files, each under a temporary name until all are written and Commit()
 * renames them: a failure leaves no partial output (the destructor removes what is left).
 * \ingroup CurveFiducialRegistration */
class OutputFiles
{
public:
  OutputFiles() = default;
  OutputFiles(const OutputFiles &) = delete;
  OutputFiles &
  operator=(const OutputFiles &) = delete;
  ~OutputFiles();
  /** The temporary name to write `path` under. */
  std::string
  Temporary(const std::string & path);
  void
  Commit();

private:
  std::vector<std::pair<std::string, std::string>> m_Files;
};

/** \class RegistrationOutput
 * \brief One way the registration tool hands its result on (a file, a message to the robot):
 * its parameters, their reading and checking before the work, and its writing.
 * \ingroup CurveFiducialRegistration */
class RegistrationOutput
{
public:
  /** When it is made: among the files; after them (it records them: the report); or once they
   * are committed, and only for a converged registration (it hands it on: the robot). */
  enum class Stage
  {
    WithTheFiles,
    AfterTheFiles,
    AfterTheCommit
  };
  /** How the tool treats it. */
  struct Role
  {
    std::string group, groupDescription; ///< its parameters' group; outputs of one group follow each other
    std::string noun;                    ///< for a progress comment: "the report"
    Stage       stage = Stage::WithTheFiles;
    bool onRefusal = false;  ///< written on a refusal too (exits 4, 5, 6, 8): it shows the best pose, not for the robot
    bool needsImage = false; ///< needs the image's pixels after the pose (kept as they stream)
    double                          progressShare = 0; ///< its share of the writing stage's progress
    std::vector<EnumName<ExitCode>> failures{ { ExitOutputFailed, "output-failed" } }; ///< and their status names
  };
  /** A file it writes: the flag naming it, its path and the extensions it may end in. */
  struct File
  {
    std::string              flag, path;
    std::vector<std::string> extensions;
  };

  virtual ~RegistrationOutput() = default;
  const Role &
  GetRole() const
  {
    return m_Role;
  }
  /** Its rows of the table, in its group. */
  virtual void
  AddParameters(ParameterTable & table) const = 0;
  /** Reads its arguments; checks them alone and against the inputs (ToolError). */
  virtual void
  Read(const Arguments & args, const RunInputs & inputs) = 0;
  virtual bool
  IsRequested() const = 0;
  /** The files asked for, checked before the work (RegistrationOutputs::Check). */
  virtual std::vector<File>
  Files() const
  {
    return {};
  }
  /** Its checks before the work beyond those of its files. */
  virtual void
  Check(const RunInputs &) const
  {}
  /** Writes it (files under `files`' temporary names); ToolError or any exception on failure. */
  virtual void
  Write(Outcome & outcome, OutputFiles & files) const = 0;

protected:
  Role m_Role;
};

/** \class RegistrationOutputs
 * \brief The registration tool's outputs, in the order of their parameters: the tool walks
 * this list to add, read and check their parameters and to write them.
 * \ingroup CurveFiducialRegistration */
class RegistrationOutputs
{
public:
  void
  Add(std::unique_ptr<RegistrationOutput> output);
  /** Each output's parameters, a group started where the group changes. */
  void
  AddParameters(ParameterTable & table) const;
  void
  Read(const Arguments & args, const RunInputs & inputs);
  /** Before the work: every file's name and directory, then that none is an input (it would
   * destroy it), then each output's own checks. */
  void
  Check(const RunInputs & inputs) const;
  bool
  NeedImage() const;
  /** Writes the files asked for and commits them; for a refusal (outcome.context.refusal set)
   * only those written on a refusal (Role::onRefusal). ToolError(ExitOutputFailed) for any
   * failure that is not a ToolError already. */
  void
  Write(Outcome & outcome, ProgressReporter & progress, std::chrono::steady_clock::time_point start) const;
  /** After Write: those that hand on a converged registration whose files are written. */
  void
  HandOn(Outcome & outcome) const;
  /** Every output's failures, each exit code once, in the list's order. */
  std::vector<EnumName<ExitCode>>
  Failures() const;
  /** The first output of type T, or null. */
  template <typename T>
  const T *
  Find() const
  {
    for (const auto & output : m_Outputs)
    {
      if (const T * found = dynamic_cast<const T *>(output.get()))
      {
        return found;
      }
    }
    return nullptr;
  }

private:
  std::vector<std::unique_ptr<RegistrationOutput>> m_Outputs;
};

/** Commit every (temporary, final) pair (cfr::CommitTemporary: flushed, renamed, the directory
 * flushed), or none: on a failure the ones done are kept and the remaining temporaries removed;
 * throws ToolError(ExitOutputFailed) naming the file and the system's reason. */
void
CommitFiles(const std::vector<std::pair<std::string, std::string>> & temporaryToFinal);

} // namespace cli
} // namespace cfr

#endif
