/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkSpatialRegistrationObjectWriter_h
#define itkSpatialRegistrationObjectWriter_h

#include "itkDicomSeriesReference.h"
#include "itkMatrixOffsetTransformBase.h"
#include "itkObject.h"
#include "itkObjectFactory.h"

#include <string>

namespace itk
{
/** \class SpatialRegistrationObjectWriter
 * \brief Writes the registration of an image series to the robot as a DICOM Spatial
 * Registration object (SOP class 1.2.840.10008.5.1.4.1.1.66.1), so that a hospital's archive
 * keeps it beside the images.
 *
 * In DICOM's terms (PS3.3 C.20.2, PS3.17 O) the object establishes a "Registered" frame of
 * reference, here the robot's (RobotFrameOfReferenceUID, given or generated), and registers
 * the referenced images, the "Source", to it: its Frame of Reference Transformation Matrix
 * maps a point of the image series' patient coordinates (LPS mm) to the robot frame
 * (C.20.2.1.1: the matrix AMB takes a point of RCS B into RCS A, with B the source and A the
 * registered frame). That is **robot_from_image**, the inverse of the image_from_robot
 * transform this writer takes (what CurveFiducialRegistrationFilter outputs).
 *
 * The object joins the series' study and patient, references every instance of the series
 * (Registration Sequence and Common Instance Reference), records the method as Fiducial
 * Alignment (DCM 125022) and the matrix as RIGID. The file is written to a temporary name
 * beside FileName and renamed into place: no reader sees a partial file.
 * \ingroup CurveFiducialRegistration
 */
class SpatialRegistrationObjectWriter : public Object
{
public:
  ITK_DISALLOW_COPY_AND_MOVE(SpatialRegistrationObjectWriter);
  using Self = SpatialRegistrationObjectWriter;
  using Superclass = Object;
  using Pointer = SmartPointer<Self>;
  using ConstPointer = SmartPointer<const Self>;
  itkNewMacro(Self);
  itkTypeMacro(SpatialRegistrationObjectWriter, Object);

  using TransformType = MatrixOffsetTransformBase<double, 3, 3>;
  using MatrixType = Matrix<double, 4, 4>;

  itkSetStringMacro(FileName);
  itkGetStringMacro(FileName);
  /** image_from_robot, rigid (as the registration filter outputs it). */
  itkSetConstObjectMacro(Transform, TransformType);
  itkGetConstObjectMacro(Transform, TransformType);
  /** The registered series (ReadDicomSeriesReference reads it from its files). */
  void
  SetSeries(const DicomSeriesReference & series);
  const DicomSeriesReference &
  GetSeries() const
  {
    return m_Series;
  }
  /** The robot's Frame of Reference UID; empty (the default): a new one is generated, and
   * GetRobotFrameOfReferenceUID gives it after Write. */
  itkSetStringMacro(RobotFrameOfReferenceUID);
  itkGetStringMacro(RobotFrameOfReferenceUID);
  itkSetStringMacro(SeriesDescription); ///< default "Robot registration"
  itkGetStringMacro(SeriesDescription);
  /** The object's Series Number (0020,0011); by default 1000, apart from the numbers scanners
   * give the image series of a study (1, 2, ...). */
  itkSetMacro(SeriesNumber, int);
  itkGetConstMacro(SeriesNumber, int);
  itkSetStringMacro(SoftwareVersions); ///< (0018,1020), e.g. the tool's version; none by default
  itkGetStringMacro(SoftwareVersions);

  /** The UIDs of the object written by the last Write. */
  itkGetStringMacro(SOPInstanceUID);
  itkGetStringMacro(SeriesInstanceUID);

  /** Writes the object; throws ExceptionObject naming what is missing or wrong (nothing is
   * written then). */
  void
  Write();

  /** Whether `uid` is a valid DICOM UID (digits and dots, at most 64 characters). */
  static bool
  IsValidUID(const std::string & uid);

  /** The matrix the object carries for `imageFromRobot`: robot_from_image, row-major as
   * (3006,00C6) lists it. */
  static MatrixType
  RobotFromImage(const TransformType * imageFromRobot);

protected:
  SpatialRegistrationObjectWriter() = default;
  ~SpatialRegistrationObjectWriter() override = default;
  void
  PrintSelf(std::ostream & os, Indent indent) const override;

private:
  std::string                 m_FileName;
  TransformType::ConstPointer m_Transform;
  DicomSeriesReference        m_Series;
  std::string                 m_RobotFrameOfReferenceUID;
  std::string                 m_SeriesDescription = "Robot registration";
  std::string                 m_SoftwareVersions;
  int                         m_SeriesNumber = 1000;
  std::string                 m_SOPInstanceUID;
  std::string                 m_SeriesInstanceUID;
};

} // namespace itk

#endif
