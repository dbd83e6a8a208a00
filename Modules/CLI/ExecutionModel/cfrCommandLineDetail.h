/*=========================================================================
 *  CurveFiducialRegistration — command-line tool support.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef cfrCommandLineDetail_h
#define cfrCommandLineDetail_h

// What the table, the parser and the two writers share; not for the tools.
#include "cfrParameter.h"

#include <string>

namespace cfr
{
namespace cli
{
namespace detail
{
/** A bad command line: ToolError(ExitBadArguments) with the message and a pointer to --help. */
[[noreturn]] void
Bad(const std::string & message);

/** The row states a minimum or a maximum (the other end is then the wide one). */
bool
HasBounds(const Parameter & p);

/** `text` is a decimal integer in long long's range, all of it; `value` is what it reads as. */
bool
IsInteger(const std::string & text, long long & value);

/** A number as the XML states it: an Integer parameter's as an integer (QString::toInt), any
 * other's as the shortest decimal that reads back, never in exponent form. */
std::string
XmlNumber(const Parameter & p, double v);

/** What a flag's value looks like in --help and in "needs a value" messages, e.g. " <x,y,z>". */
const char *
ValueHint(const Parameter & p);

/** Checks one value against its parameter's type, so errors name the flag at parse time;
 * throws as Bad does. */
void
CheckValue(const Parameter & p, const std::string & value);
} // namespace detail
} // namespace cli
} // namespace cfr

#endif
