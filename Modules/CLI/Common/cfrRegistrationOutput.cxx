/*=========================================================================
 *  CurveFiducialRegistration — command-line tool support.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrRegistrationOutput.h"

#include "cfrFileUtilities.h"

#include <algorithm>
#include <filesystem>
#include <sys/stat.h>
#include <unistd.h>

namespace cfr
{
namespace cli
{
namespace
{
bool
EndsWith(const std::string & s, const std::string & tail)
{
  return s.size() >= tail.size() && std::equal(tail.rbegin(), tail.rend(), s.rbegin(), [](char a, char b) {
           return std::tolower(a) == std::tolower(b);
         });
}

bool
IsDirectory(const std::string & path)
{
  struct stat st;
  return stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}

// Fails early, before the long stages, when an output cannot be written where asked.
void
CheckOutputPath(const RegistrationOutput::File & file)
{
  const std::string & flag = file.flag;
  const std::string & path = file.path;
  if (std::none_of(
        file.extensions.begin(), file.extensions.end(), [&](const std::string & e) { return EndsWith(path, e); }))
  {
    std::string list;
    for (const std::string & e : file.extensions)
    {
      list += (list.empty() ? "" : ", ") + e;
    }
    throw ToolError(ExitBadArguments, flag + " " + path + ": the file name must end in " + list);
  }
  if (IsDirectory(path))
  {
    throw ToolError(ExitBadArguments, flag + " " + path + " is a directory; give a file name");
  }
  const auto        slash = path.find_last_of('/');
  const std::string dir = slash == std::string::npos ? "." : (slash == 0 ? "/" : path.substr(0, slash));
  if (!IsDirectory(dir) || access(dir.c_str(), W_OK) != 0)
  {
    throw ToolError(ExitOutputFailed,
                    flag + " " + path + ": the directory " + dir +
                      " does not exist or is not writable; create it or choose another path");
  }
}

// Each input file as (flag, path): a DICOM directory's files each, the pattern when it is a file.
std::vector<std::pair<std::string, std::string>>
InputFiles(const RunInputs & run)
{
  std::vector<std::pair<std::string, std::string>> inputs;
  std::error_code                                  ec;
  if (!run.input.empty() && std::filesystem::is_directory(run.input, ec))
  {
    for (std::filesystem::directory_iterator it(run.input, ec), end; !ec && it != end; it.increment(ec))
    {
      inputs.emplace_back("--input", it->path().string());
    }
  }
  else if (!run.input.empty())
  {
    inputs.emplace_back("--input", run.input);
  }
  for (const auto & [flag, path] : { std::pair<const char *, std::string>{ "--points", run.points },
                                     { "--pattern", run.patternSource },
                                     { "--robotFromDevice", run.robotFromDeviceFile } })
  {
    struct stat st;
    if (!path.empty() && stat(path.c_str(), &st) == 0)
    {
      inputs.emplace_back(flag, path);
    }
  }
  return inputs;
}

// Whether two paths name one file: the same path once links are resolved, or the same inode (a
// hard link).
bool
SameFile(const std::string & a, const std::string & b)
{
  struct stat sa, sb;
  if (stat(a.c_str(), &sa) == 0 && stat(b.c_str(), &sb) == 0 && sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino)
  {
    return true;
  }
  std::error_code ec1, ec2;
  const auto      ca = std::filesystem::weakly_canonical(a, ec1), cb = std::filesystem::weakly_canonical(b, ec2);
  return !ec1 && !ec2 && ca == cb;
}

// An output that is (or, through a link, resolves to) an input would destroy it.
void
CheckIsNotAnInput(const RegistrationOutput::File &                         file,
                  const std::vector<std::pair<std::string, std::string>> & inputs)
{
  for (const auto & [inputFlag, input] : inputs)
  {
    if (SameFile(file.path, input))
    {
      throw ToolError(ExitBadArguments,
                      file.flag + " " + file.path + " is the input " + inputFlag + " " + input +
                        (file.path == input ? "" : " (a link to it, or it under another name)") +
                        ": writing it would destroy the input; choose another output name");
    }
  }
}

double
SecondsSince(std::chrono::steady_clock::time_point start)
{
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}
} // namespace

OutputFiles::~OutputFiles()
{
  for (const auto & f : m_Files)
  {
    DiscardTemporary(f.first); // left only when a later step failed
  }
}

std::string
OutputFiles::Temporary(const std::string & path)
{
  m_Files.emplace_back(TemporarySibling(path), path);
  return m_Files.back().first;
}

void
OutputFiles::Commit()
{
  CommitFiles(m_Files);
  m_Files.clear();
}

void
RegistrationOutputs::Add(std::unique_ptr<RegistrationOutput> output)
{
  m_Outputs.push_back(std::move(output));
}

void
RegistrationOutputs::AddParameters(ParameterTable & table) const
{
  std::string group;
  for (const auto & output : m_Outputs)
  {
    const RegistrationOutput::Role & role = output->GetRole();
    if (role.group != group)
    {
      table.AddGroup(role.group, role.groupDescription);
      group = role.group;
    }
    output->AddParameters(table);
  }
}

void
RegistrationOutputs::Read(const Arguments & args, const RunInputs & inputs)
{
  for (const auto & output : m_Outputs)
  {
    output->Read(args, inputs);
  }
}

void
RegistrationOutputs::Check(const RunInputs & inputs) const
{
  std::vector<RegistrationOutput::File> files;
  for (const auto & output : m_Outputs)
  {
    const std::vector<RegistrationOutput::File> own = output->Files();
    files.insert(files.end(), own.begin(), own.end());
  }
  for (const RegistrationOutput::File & file : files)
  {
    CheckOutputPath(file); // a typo in an output path should not cost a long detection
  }
  const auto inputFiles = InputFiles(inputs);
  for (const RegistrationOutput::File & file : files)
  {
    CheckIsNotAnInput(file, inputFiles);
  }
  for (const auto & output : m_Outputs)
  {
    output->Check(inputs);
  }
}

bool
RegistrationOutputs::NeedImage() const
{
  return std::any_of(
    m_Outputs.begin(), m_Outputs.end(), [](const auto & o) { return o->GetRole().needsImage && o->IsRequested(); });
}

void
RegistrationOutputs::Write(Outcome & outcome, ProgressReporter & progress,
                           std::chrono::steady_clock::time_point start) const
{
  const bool  refused = outcome.context.refusal.exitCode != 0;
  std::string only; // "the report and the QC picture"
  for (const auto & output : m_Outputs)
  {
    const bool shown = output->GetRole().onRefusal && output->IsRequested();
    only += shown ? (only.empty() ? "" : " and ") + output->GetRole().noun : "";
  }
  if (refused && only.empty())
  {
    return;
  }
  progress.StartStage("Writing", "Writing " + (refused ? only : std::string("the outputs")));
  try
  {
    OutputFiles files;
    double      done = 0;
    for (const auto stage : { RegistrationOutput::Stage::WithTheFiles, RegistrationOutput::Stage::AfterTheFiles })
    {
      if (stage == RegistrationOutput::Stage::AfterTheFiles)
      {
        outcome.context.elapsedSeconds = SecondsSince(start); // what the record says of the run
      }
      for (const auto & output : m_Outputs)
      {
        const RegistrationOutput::Role & role = output->GetRole();
        if (role.stage == stage && output->IsRequested() && (!refused || role.onRefusal))
        {
          output->Write(outcome, files);
        }
        if (role.stage == stage && role.progressShare > 0)
        {
          progress.Update(done += role.progressShare);
        }
      }
    }
    files.Commit();
  }
  catch (const ToolError &)
  {
    throw;
  }
  catch (const itk::ExceptionObject & e)
  {
    throw ToolError(ExitOutputFailed, std::string("cannot write the outputs: ") + e.GetDescription());
  }
  catch (const std::exception & e)
  {
    throw ToolError(ExitOutputFailed, std::string("cannot write the outputs: ") + e.what());
  }
  outcome.context.elapsedSeconds = SecondsSince(start);
  progress.EndStage();
}

void
RegistrationOutputs::HandOn(Outcome & outcome) const
{
  for (const auto & output : m_Outputs)
  {
    if (output->GetRole().stage == RegistrationOutput::Stage::AfterTheCommit && output->IsRequested() &&
        outcome.result.Succeeded())
    {
      OutputFiles none;
      output->Write(outcome, none);
    }
  }
}

std::vector<EnumName<ExitCode>>
RegistrationOutputs::Failures() const
{
  std::vector<EnumName<ExitCode>> failures;
  for (const auto & output : m_Outputs)
  {
    for (const EnumName<ExitCode> & f : output->GetRole().failures)
    {
      if (std::none_of(failures.begin(), failures.end(), [&](const auto & g) { return g.value == f.value; }))
      {
        failures.push_back(f);
      }
    }
  }
  return failures;
}

void
CommitFiles(const std::vector<std::pair<std::string, std::string>> & temporaryToFinal)
{
  for (std::size_t i = 0; i < temporaryToFinal.size(); ++i)
  {
    try
    {
      // Flushed, renamed, the directory flushed: the outputs are on the disk when we exit 0.
      CommitTemporary(temporaryToFinal[i].first, temporaryToFinal[i].second);
    }
    catch (const std::exception & e)
    {
      for (std::size_t j = i + 1; j < temporaryToFinal.size(); ++j)
      {
        DiscardTemporary(temporaryToFinal[j].first);
      }
      throw ToolError(ExitOutputFailed, e.what());
    }
  }
}

} // namespace cli
} // namespace cfr
