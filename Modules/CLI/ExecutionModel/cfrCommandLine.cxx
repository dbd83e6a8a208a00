/*=========================================================================
 *  CurveFiducialRegistration — command-line tool support.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrCommandLine.h"

#include "cfrFileUtilities.h"

#include "itkMacro.h"
#include "itkObject.h"

#include <iostream>

namespace cfr
{
namespace cli
{
namespace
{
// Writes what the body returned, if Slicer asked for it; a failure to write is an output error.
int
WriteReturnValues(const ParameterTable & table, const Arguments & args, const ReturnValues & values, int code)
{
  if (args.returnParameterFile.empty())
  {
    return code;
  }
  try
  {
    WriteFileAtomically(args.returnParameterFile, values.Text());
  }
  catch (const std::exception & e)
  {
    std::cerr << table.executable << ": error: --returnparameterfile: " << e.what() << std::endl;
    return code == ExitSuccess ? ExitOutputFailed : code;
  }
  return code;
}
} // namespace

int
RunTool(const ParameterTable & table, int argc, const char * const * argv,
        const std::function<int(const Arguments &, ReturnValues &)> & body, bool usageWhenEmpty)
{
  // ITK's warnings (e.g. GDCM's "No Series were found") repeat what our messages say better.
  itk::Object::GlobalWarningDisplayOff();
  Arguments    args;
  ReturnValues values(table);
  try
  {
    args = table.Parse(argc, argv);
    if (args.xmlRequested)
    {
      std::cout << table.Xml();
      return ExitSuccess;
    }
    if (args.versionRequested)
    {
      std::cout << table.executable << " " << table.version << "\n";
      return ExitSuccess;
    }
    if (args.helpRequested || (usageWhenEmpty && args.count == 0))
    {
      std::cout << table.Usage();
      return args.helpRequested ? ExitSuccess : ExitBadArguments;
    }
    const int code = body(args, values);
    return WriteReturnValues(table, args, values, code);
  }
  catch (const ToolError & e)
  {
    std::cout << std::flush;
    std::cerr << table.executable << ": error: " << e.what() << std::endl;
    return WriteReturnValues(table, args, values, e.GetCode());
  }
  catch (const itk::ExceptionObject & e)
  {
    std::cerr << table.executable << ": internal error: " << e.GetDescription() << std::endl;
    return WriteReturnValues(table, args, values, ExitInternalError);
  }
  catch (const std::exception & e)
  {
    std::cerr << table.executable << ": internal error: " << e.what() << std::endl;
    return WriteReturnValues(table, args, values, ExitInternalError);
  }
}

int
RunTool(const ParameterTable & table, int argc, const char * const * argv,
        const std::function<int(const Arguments &)> & body, bool usageWhenEmpty)
{
  return RunTool(
    table, argc, argv, [&body](const Arguments & args, ReturnValues &) { return body(args); }, usageWhenEmpty);
}

} // namespace cli
} // namespace cfr
