/*=========================================================================
 *  CurveFiducialRegistration — command-line tool support.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrProgressReporter.h"

#include "cfrEnumNames.h"

#include "itkProcessObject.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <optional>
#include <stdexcept>
#include <unistd.h>

namespace cfr
{
namespace cli
{
namespace
{
constexpr EnumNames<ProgressReporter::Mode, 3> ModeNames{ { { ProgressReporter::Mode::Slicer, "slicer" },
                                                            { ProgressReporter::Mode::Bar, "bar" },
                                                            { ProgressReporter::Mode::None, "none" } } };

class ProgressCommand : public itk::Command
{
public:
  using Self = ProgressCommand;
  using Pointer = itk::SmartPointer<Self>;
  itkNewMacro(Self);
  void
  SetReporter(ProgressReporter * reporter)
  {
    m_Reporter = reporter;
  }
  void
  Execute(itk::Object * caller, const itk::EventObject & event) override
  {
    Execute(static_cast<const itk::Object *>(caller), event);
  }
  void
  Execute(const itk::Object * caller, const itk::EventObject & event) override
  {
    const auto * process = dynamic_cast<const itk::ProcessObject *>(caller);
    if (m_Reporter && process && itk::ProgressEvent().CheckEvent(&event))
    {
      m_Reporter->Update(process->GetProgress());
    }
  }

private:
  ProgressReporter * m_Reporter = nullptr;
};
} // namespace

ProgressReporter::Mode
ProgressReporter::ModeFromString(const std::string & mode)
{
  if (const std::optional<Mode> named = ValueOf(ModeNames, mode))
  {
    return *named;
  }
  if (mode != "auto")
  {
    throw std::invalid_argument("unknown progress mode \"" + mode + "\"; choose auto, " + NamesOf(ModeNames));
  }
  if (std::getenv("SLICER_HOME") || !isatty(STDOUT_FILENO))
  {
    return Mode::Slicer;
  }
  return isatty(STDERR_FILENO) ? Mode::Bar : Mode::None;
}

void
ProgressReporter::AddParameters(ParameterTable & t)
{
  t.AddGroup("Advanced", "Progress reporting.", true);
  Parameter p = { "progress",
                  "progress",
                  0,
                  ParameterType::StringEnumeration,
                  "",
                  "Progress",
                  "auto: 3D Slicer's filter-progress lines when run by Slicer or when standard output is not a "
                  "terminal, else a progress bar on standard error; slicer, bar or none to choose." };
  p.defaultValue = "auto";
  p.elements = { "auto" };
  for (const auto & mode : ModeNames)
  {
    p.elements.push_back(mode.name);
  }
  t.Add(p);
}

ProgressReporter::ProgressReporter(Mode mode, std::vector<Stage> stages)
  : m_Mode(mode)
  , m_Stages(std::move(stages))
{}

ProgressReporter::~ProgressReporter()
{
  if (m_Mode == Mode::Bar && m_Current >= 0 && m_LastShown >= 0)
  {
    std::cerr << std::endl;
  }
}

double
ProgressReporter::Overall(double fraction) const
{
  double total = 0, before = 0, weight = 0;
  for (std::size_t k = 0; k < m_Stages.size(); ++k)
  {
    total += m_Stages[k].weight;
    if (static_cast<int>(k) < m_Current)
    {
      before += m_Stages[k].weight;
    }
    else if (static_cast<int>(k) == m_Current)
    {
      weight = m_Stages[k].weight;
    }
  }
  return total > 0 ? (before + weight * fraction) / total : fraction;
}

void
ProgressReporter::StartStage(const std::string & name, const std::string & comment)
{
  m_Current = -1;
  for (std::size_t k = 0; k < m_Stages.size(); ++k)
  {
    if (m_Stages[k].name == name)
    {
      m_Current = static_cast<int>(k);
    }
  }
  m_Name = name;
  m_LastShown = -1000;
  m_Start = std::chrono::steady_clock::now();
  if (m_Mode == Mode::Slicer)
  {
    std::cout << "<filter-start>\n<filter-name>" << name << "</filter-name>\n<filter-comment>" << comment
              << "</filter-comment>\n</filter-start>" << std::endl;
  }
  Update(0.0);
}

void
ProgressReporter::Update(double fraction)
{
  fraction = std::clamp(fraction, 0.0, 1.0);
  const int permille = static_cast<int>(fraction * 1000);
  // Redraw only on visible change: ITK filters report progress very often.
  if (m_Mode == Mode::None || permille / 10 == m_LastShown / 10)
  {
    return;
  }
  m_LastShown = permille;
  if (m_Mode == Mode::Slicer)
  {
    std::cout << "<filter-progress>" << Overall(fraction) << "</filter-progress>\n<filter-stage-progress>" << fraction
              << "</filter-stage-progress>" << std::endl;
    return;
  }
  const int width = 30, filled = static_cast<int>(fraction * width);
  char      label[24];
  std::snprintf(label, sizeof label, "%-12.12s", m_Name.c_str());
  std::cerr << '\r' << label << " [" << std::string(filled, '#') << std::string(width - filled, ' ') << "] "
            << permille / 10 << "%" << std::flush;
}

void
ProgressReporter::EndStage()
{
  Update(1.0);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - m_Start).count();
  if (m_Mode == Mode::Slicer)
  {
    std::cout << "<filter-end>\n<filter-name>" << m_Name << "</filter-name>\n<filter-time>" << seconds
              << "</filter-time>\n</filter-end>" << std::endl;
  }
  else if (m_Mode == Mode::Bar)
  {
    std::cerr << std::endl;
    m_LastShown = -1000;
  }
  m_Current = -1;
}

itk::Command::Pointer
ProgressReporter::MakeCommand()
{
  auto command = ProgressCommand::New();
  command->SetReporter(this);
  return command.GetPointer();
}

} // namespace cli
} // namespace cfr
