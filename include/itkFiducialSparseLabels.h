/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkFiducialSparseLabels_h
#define itkFiducialSparseLabels_h

#include "itkFiducialTopHat.h"

#include <algorithm>
#include <cstddef>
#include <vector>

namespace itk
{
namespace CurveFiducialDetail
{
/** 8-connected components of a set of pixels of an nx × ny slice, labelled 1..n in the order
 * of their first pixel. The label image is zero except at the pixels of the last labelling,
 * so a new one clears only those: no pass over the whole slice. */
class SparseLabels
{
public:
  /** Labels the `count` pixels (indices in raster order); returns the number of components. */
  int
  Label(const std::size_t * pixels, std::size_t count, std::size_t nx, std::size_t ny)
  {
    for (std::size_t p : m_Pixels)
    {
      m_Label[p] = 0;
    }
    m_Label.resize(nx * ny, 0);
    m_Pixels.assign(pixels, pixels + count);
    for (std::size_t p : m_Pixels)
    {
      m_Label[p] = -1; // to be labelled
    }
    int n = 0;
    for (std::size_t start : m_Pixels)
    {
      if (m_Label[start] != -1)
      {
        continue;
      }
      m_Label[start] = ++n;
      m_Stack.assign(1, start);
      while (!m_Stack.empty())
      {
        const std::size_t p = m_Stack.back();
        m_Stack.pop_back();
        const long x = long(p % nx), y = long(p / nx);
        for (long yy = std::max(0L, y - 1); yy <= std::min(long(ny) - 1, y + 1); ++yy)
        {
          for (long xx = std::max(0L, x - 1); xx <= std::min(long(nx) - 1, x + 1); ++xx)
          {
            const std::size_t q = std::size_t(yy) * nx + std::size_t(xx);
            if (m_Label[q] == -1)
            {
              m_Label[q] = n;
              m_Stack.push_back(q);
            }
          }
        }
      }
    }
    return n;
  }

  /** The label of pixel i (0: not in the set). */
  int
  operator[](std::size_t i) const
  {
    return m_Label[i];
  }

  /** The labelled pixels, in raster order. */
  const std::vector<std::size_t> &
  Pixels() const
  {
    return m_Pixels;
  }

private:
  WorkBuffer<int>          m_Label;
  std::vector<std::size_t> m_Pixels, m_Stack;
};
} // namespace CurveFiducialDetail
} // namespace itk

#endif
