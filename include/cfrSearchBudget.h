/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef cfrSearchBudget_h
#define cfrSearchBudget_h

#include <chrono>
#include <string>

namespace cfr
{
/** \class SearchBudget
 * \brief What the correspondence search may still spend: a count of hypotheses (deterministic:
 * the same data end the same way on any machine) and an optional wall-clock limit (a guard for
 * the procedure room). Once either runs out every Spend fails, so each loop of the search ends
 * at its next hypothesis.
 * \ingroup CurveFiducialRegistration
 */
class SearchBudget
{
public:
  /** `maxHypotheses` ≤ 0: no count limit; `seconds` ≤ 0: no time limit. */
  SearchBudget(long long maxHypotheses, double seconds);

  /** Take `n` hypotheses from the budget; false (nothing taken) once it is spent. The clock is
   * read at every call, so the time limit is overrun by at most one hypothesis's work. */
  bool
  Spend(long long n = 1);

  /** For work between hypotheses (pairs of fiducials weighed for a triangle): reads the clock,
   * spends the budget once the time limit has passed, and returns Spent(). Takes nothing from
   * the count, so the hypotheses a search tries stay the same on every machine. */
  bool
  Exhausted();

  /** True once a Spend has failed: the search did not run to its own end. */
  bool
  Spent() const
  {
    return m_Spent;
  }
  /** True if the time limit, not the count, spent the budget. */
  bool
  TimedOut() const
  {
    return m_TimedOut;
  }
  long long
  Used() const
  {
    return m_Used;
  }
  long long
  Limit() const
  {
    return m_Max;
  }
  double
  Seconds() const;
  /** What ran out, for messages: "the budget of N hypotheses" or "the time limit of T s"; empty if nothing. */
  std::string
  Why() const;

private:
  long long                             m_Max;
  double                                m_Seconds;
  long long                             m_Used = 0;
  bool                                  m_Spent = false;
  bool                                  m_TimedOut = false;
  std::chrono::steady_clock::time_point m_Start;
};

} // namespace cfr

#endif
