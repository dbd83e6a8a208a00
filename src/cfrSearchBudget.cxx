/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrSearchBudget.h"

#include <sstream>

namespace cfr
{
SearchBudget::SearchBudget(long long maxHypotheses, double seconds)
  : m_Max(maxHypotheses)
  , m_Seconds(seconds)
  , m_Start(std::chrono::steady_clock::now())
{}

bool
SearchBudget::Spend(long long n)
{
  if (m_Spent)
  {
    return false;
  }
  if (m_Max > 0 && m_Used + n > m_Max)
  {
    m_Spent = true;
    return false;
  }
  m_Used += n;
  // The clock on every hypothesis: one costs from microseconds to a tenth of a second (a large
  // pattern), a reading of the clock some nanoseconds.
  if (m_Seconds > 0 && Seconds() > m_Seconds)
  {
    m_Spent = m_TimedOut = true;
    return false;
  }
  return true;
}

bool
SearchBudget::Exhausted()
{
  if (!m_Spent && m_Seconds > 0 && Seconds() > m_Seconds)
  {
    m_Spent = m_TimedOut = true;
  }
  return m_Spent;
}

double
SearchBudget::Seconds() const
{
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - m_Start).count();
}

std::string
SearchBudget::Why() const
{
  if (!m_Spent)
  {
    return std::string();
  }
  std::ostringstream out;
  if (m_TimedOut)
  {
    out << "the time limit of " << m_Seconds << " s";
  }
  else
  {
    out << "the budget of " << m_Max << " hypotheses";
  }
  return out.str();
}

} // namespace cfr
