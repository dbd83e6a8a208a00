/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrOrientedBox.h"

#include <cmath>
#include <iomanip>
#include <sstream>
#include <stdexcept>
#include <string>

namespace cfr
{
bool
OrientedBox::Contains(const Vector3 & point) const
{
  return ((axes.transpose() * (point - center)).cwiseAbs() - radius).maxCoeff() <= 0;
}

void
OrientedBox::Bounds(Vector3 & lower, Vector3 & upper) const
{
  // Each world axis reaches as far as the box's half-widths project onto it.
  const Vector3 extent = axes.cwiseAbs() * radius;
  lower = center - extent;
  upper = center + extent;
}

bool
OrientedBox::IsAxisAligned() const
{
  return axes.isIdentity(0);
}

OrientedBox
OrientedBox::FromCorners(const Vector3 & a, const Vector3 & b)
{
  OrientedBox box;
  box.center = 0.5 * (a + b);
  box.radius = 0.5 * (b - a).cwiseAbs();
  return box;
}

OrientedBox
OrientedBoxFromNumbers(const std::vector<double> & numbers)
{
  if (numbers.size() != 6 && numbers.size() != 15)
  {
    throw std::invalid_argument("needs 6 numbers (centre, half-widths) or 15 (then the 3x3 axes, row by row), has " +
                                std::to_string(numbers.size()));
  }
  for (double v : numbers)
  {
    if (!std::isfinite(v))
    {
      throw std::invalid_argument("needs finite numbers");
    }
  }
  OrientedBox box;
  box.center = Vector3(numbers[0], numbers[1], numbers[2]);
  box.radius = Vector3(numbers[3], numbers[4], numbers[5]);
  if (!(box.radius.minCoeff() > 0))
  {
    throw std::invalid_argument("needs positive half-widths rx,ry,rz");
  }
  if (numbers.size() == 15)
  {
    Matrix3 axes;
    for (int row = 0; row < 3; ++row)
    {
      for (int col = 0; col < 3; ++col)
      {
        axes(row, col) = numbers[6 + 3 * row + col];
      }
    }
    const double deviation = (axes.transpose() * axes - Matrix3::Identity()).cwiseAbs().maxCoeff();
    if (!(deviation <= 1e-4))
    {
      std::ostringstream message;
      message << "needs orthonormal axes (A^T A is off the identity by " << std::setprecision(3) << deviation << ")";
      throw std::invalid_argument(message.str());
    }
    // Exactly orthonormal, keeping the handedness given (a mirrored box is the same box).
    const double sign = axes.determinant() < 0 ? -1.0 : 1.0;
    Matrix3      flip = Matrix3::Identity();
    flip(2, 2) = sign;
    box.axes = NearestRotation(axes * flip) * flip;
  }
  return box;
}

} // namespace cfr
