/*=========================================================================
 *  CurveFiducialRegistration — command-line tool support.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef cfrProgressReporter_h
#define cfrProgressReporter_h

#include "cfrParameterTable.h"

#include "itkCommand.h"

#include <chrono>
#include <string>
#include <vector>

namespace cfr
{
namespace cli
{
/** \class ProgressReporter
 * \brief Progress of a tool's stages: 3D Slicer's <filter-start>/<filter-progress>/<filter-end>
 * lines on standard output, or a progress bar on a terminal's standard error, or nothing.
 * Stages have weights, so the overall fraction Slicer shows moves evenly.
 * \ingroup CurveFiducialRegistration
 */
class ProgressReporter
{
public:
  enum class Mode
  {
    None,
    Slicer,
    Bar
  };
  /** "slicer", "bar", "none" or "auto": Slicer's lines when run by 3D Slicer (SLICER_HOME
   * set) or when standard output is not a terminal, else a bar if standard error is one. */
  static Mode
  ModeFromString(const std::string & mode);

  /** The "Advanced" group with the --progress parameter every tool takes (ModeFromString reads it). */
  static void
  AddParameters(ParameterTable & table);

  struct Stage
  {
    std::string name;
    double      weight = 1.0;
  };
  ProgressReporter(Mode mode, std::vector<Stage> stages);
  ~ProgressReporter();

  void
  StartStage(const std::string & name, const std::string & comment);
  /** Progress within the current stage, in [0, 1]. */
  void
  Update(double fraction);
  void
  EndStage();

  Mode
  GetMode() const
  {
    return m_Mode;
  }

  /** An ITK observer forwarding a ProcessObject's ProgressEvent to Update. */
  itk::Command::Pointer
  MakeCommand();

private:
  double
  Overall(double fraction) const;

  Mode                                  m_Mode;
  std::vector<Stage>                    m_Stages;
  int                                   m_Current = -1;
  std::string                           m_Name;
  int                                   m_LastShown = -1000;
  std::chrono::steady_clock::time_point m_Start;
};

} // namespace cli
} // namespace cfr

#endif
