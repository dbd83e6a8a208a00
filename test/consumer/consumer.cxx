// Uses the installed headers and libraries as a user's project would: a pattern, simulated
// fiducial candidates, the registration filter, and its image_from_robot transform.
#include "cfrPatternFile.h"
#include "itkCurveFiducialRegistrationFilter.h"

#include <iostream>

int
main()
{
  const cfr::FiducialPattern pattern = cfr::LoadPattern("paper");
  cfr::RigidTransform        deviceFromImage;
  deviceFromImage.R = cfr::RotationFromVector(cfr::Vector3(0.1, -0.2, 1.0));
  deviceFromImage.b = cfr::Vector3(2, -3, 30);

  auto                                      candidates = itk::FiducialCandidateSet::New();
  itk::FiducialCandidateSet::SliceContainer slices;
  for (int k = 0; k < 4; ++k)
  {
    itk::FiducialCandidateSlice slice;
    slice.sliceIndex = k;
    slice.plane.origin = cfr::Vector3(0, 0, 5.0 * k);
    for (const cfr::ObservedPoint & p : cfr::SimulateSlice(pattern, deviceFromImage, slice.plane).points)
    {
      itk::FiducialCandidate c;
      c.position = p.position;
      slice.candidates.push_back(c);
    }
    slices.push_back(slice);
  }
  candidates->SetSlices(slices);

  auto registration = itk::CurveFiducialRegistrationFilter::New();
  registration->SetCandidates(candidates);
  registration->SetPattern(pattern);
  registration->Update();
  // With no calibration robot = device, so image_from_robot is the inverse of deviceFromImage.
  const cfr::Vector3    device(10, 20, 30), image = deviceFromImage.Inverse()(device);
  itk::Point<double, 3> x;
  for (unsigned i = 0; i < 3; ++i)
  {
    x[i] = device[i];
  }
  const auto   y = registration->GetTransform()->TransformPoint(x);
  const double error = (cfr::Vector3(y[0], y[1], y[2]) - image).norm();
  std::cout << "consumer: " << cfr::ToString(registration->GetResult().status) << ", error " << error << " mm\n";
  return registration->GetResult().Succeeded() && error < 1e-6 ? 0 : 1;
}
