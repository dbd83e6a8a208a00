/*=========================================================================
 *  CurveFiducialRegistration — the DICOM pixel read in the stored type: the type it
 *  chooses for each way slices store their values and rescale, and, for each, the same voxels
 *  and grid as ITK's ImageSeriesReader<float> with GDCMImageIO, which it replaces.
 *=========================================================================*/
#include "itkCurveFiducialImageFile.h"
#include "itkCurveFiducialPixelTypes.h"
#include "itkDicomSeriesPixels.h"
#include "itkDicomSeriesVolumeKeeper.h"
#include "itkDicomSeriesTypedSliceConsumer.h"
#include "itkDicomTestUtilities.h"
#include "itkGDCMImageIO.h"
#include "itkImageSeriesReader.h"
#include "itkMetaDataObject.h"

#include <gtest/gtest.h>

#include <cstring>
#include <algorithm>
#include <limits>
#include <mutex>
#include <type_traits>
#include <typeinfo>

namespace fs = std::filesystem;
using namespace itk::testing;
using FloatImage = itk::Image<float, 3>;

namespace
{
/** What the reader replaced: ITK's series reader over the same sorted files, into float. */
FloatImage::Pointer
SeriesReadAsFloat(const std::vector<std::string> & files)
{
  auto reader = itk::ImageSeriesReader<FloatImage>::New();
  reader->SetImageIO(itk::GDCMImageIO::New());
  reader->SetFileNames(files);
  reader->Update();
  return reader->GetOutput();
}

itk::DicomSeriesSlices
Checked(const std::string & dir)
{
  const itk::DicomDirectoryScan scan = itk::ScanDicomDirectory(dir);
  return itk::SelectDicomSeries(scan, scan.Series().front().uid);
}

template <typename TPixel>
bool
Is(const itk::ImageBase<3> * image)
{
  return dynamic_cast<const itk::Image<TPixel, 3> *>(image) != nullptr;
}

/** What StreamDicomSeriesPixels hands over, kept: the grid and each slice's pixels as float. */
class SliceCollector : public itk::DicomSeriesTypedSliceConsumer<SliceCollector>
{
public:
  void
  Begin(itk::ImageBase<3> * grid) override
  {
    this->grid = grid;
    slicePixels = grid->GetLargestPossibleRegion().GetSize(0) * grid->GetLargestPossibleRegion().GetSize(1);
    values.assign(grid->GetLargestPossibleRegion().GetNumberOfPixels(), std::numeric_limits<float>::quiet_NaN());
    times.assign(grid->GetLargestPossibleRegion().GetSize(2), 0);
  }
  template <typename TPixel>
  void
  ConsumeSlice(itk::IndexValueType k, const TPixel * pixels)
  {
    std::lock_guard<std::mutex> lock(m_Mutex);
    ++times.at(std::size_t(k));
    std::transform(pixels,
                   pixels + slicePixels,
                   values.begin() + std::ptrdiff_t(std::size_t(k) * slicePixels),
                   [](TPixel v) { return static_cast<float>(v); });
  }

  itk::ImageBase<3>::Pointer grid;
  std::size_t                slicePixels = 0;
  std::vector<float>         values;
  std::vector<int>           times; // how often each slice came

private:
  std::mutex m_Mutex;
};

/** The streamed read of `series` against the stored read: the same grid, dictionary and pixel
 * type, each slice once with the same values bit for bit; or null when the stored read widened
 * to float after its first slice. */
void
ExpectStreamedSameAsStored(const itk::DicomSeriesSlices & series, const itk::ImageBase<3> * stored)
{
  SliceCollector             collected;
  itk::ImageBase<3>::Pointer grid = itk::StreamDicomSeriesPixels(series, collected);
  if (!grid)
  {
    ASSERT_TRUE(Is<float>(stored)) << "the stream gave up but the stored read did not widen";
    ASSERT_NE(collected.grid, nullptr);
    EXPECT_FALSE(Is<float>(collected.grid)) << "the first slice chose float: nothing to widen";
    return;
  }
  EXPECT_EQ(grid, collected.grid);
  EXPECT_EQ(typeid(*grid), typeid(*stored));
  EXPECT_EQ(grid->GetLargestPossibleRegion(), stored->GetLargestPossibleRegion());
  EXPECT_EQ(grid->GetOrigin(), stored->GetOrigin());
  EXPECT_EQ(grid->GetSpacing(), stored->GetSpacing());
  EXPECT_EQ(grid->GetDirection(), stored->GetDirection());
  EXPECT_EQ(grid->GetMetaDataDictionary().GetKeys(), stored->GetMetaDataDictionary().GetKeys());
  for (const std::string & key : stored->GetMetaDataDictionary().GetKeys())
  {
    std::string a, b;
    if (itk::ExposeMetaData<std::string>(stored->GetMetaDataDictionary(), key, a))
    {
      EXPECT_TRUE(itk::ExposeMetaData<std::string>(grid->GetMetaDataDictionary(), key, b));
      EXPECT_EQ(a, b) << key;
    }
  }
  EXPECT_EQ(collected.times, std::vector<int>(series.slices.size(), 1));
  itk::VisitCurveFiducialImage(stored, [&](const auto * image) {
    std::size_t differ = 0;
    for (std::size_t i = 0; i < collected.values.size(); ++i)
    {
      const float a = static_cast<float>(image->GetBufferPointer()[i]), b = collected.values[i];
      differ += std::memcmp(&a, &b, sizeof a) != 0;
    }
    EXPECT_EQ(differ, 0u) << "of " << collected.values.size() << " voxels";
  });
}

/** The streamed read with the volume kept (DicomSeriesVolumeKeeper around a collector):
 * null exactly where the plain stream gives up; else the stored read's image — type, grid,
 * dictionary, every voxel's bytes — while the collector still gets each slice once. */
void
ExpectKeptSameAsStored(const itk::DicomSeriesSlices & series, const itk::ImageBase<3> * stored)
{
  SliceCollector               plain, inner;
  const bool                   plainGaveUp = !itk::StreamDicomSeriesPixels(series, plain);
  itk::DicomSeriesVolumeKeeper keeper(inner);
  itk::ImageBase<3>::Pointer   kept = itk::StreamDicomSeriesPixels(series, keeper);
  ASSERT_EQ(!kept, plainGaveUp) << "the kept stream gives up exactly where the stream does";
  if (!kept)
  {
    return;
  }
  EXPECT_EQ(kept, inner.grid);
  EXPECT_EQ(inner.times, std::vector<int>(series.slices.size(), 1));
  EXPECT_EQ(typeid(*kept), typeid(*stored));
  EXPECT_EQ(kept->GetLargestPossibleRegion(), stored->GetLargestPossibleRegion());
  EXPECT_EQ(kept->GetBufferedRegion(), stored->GetBufferedRegion());
  EXPECT_EQ(kept->GetOrigin(), stored->GetOrigin());
  EXPECT_EQ(kept->GetSpacing(), stored->GetSpacing());
  EXPECT_EQ(kept->GetDirection(), stored->GetDirection());
  EXPECT_EQ(kept->GetMetaDataDictionary().GetKeys(), stored->GetMetaDataDictionary().GetKeys());
  for (const std::string & key : stored->GetMetaDataDictionary().GetKeys())
  {
    std::string a, b;
    ASSERT_TRUE(itk::ExposeMetaData<std::string>(stored->GetMetaDataDictionary(), key, a)) << key;
    EXPECT_TRUE(itk::ExposeMetaData<std::string>(kept->GetMetaDataDictionary(), key, b)) << key;
    EXPECT_EQ(a, b) << key;
  }
  itk::VisitCurveFiducialImage(stored, [&](const auto * image) {
    using ImageType = std::remove_cv_t<std::remove_pointer_t<decltype(image)>>;
    const auto * volume = dynamic_cast<const ImageType *>(kept.GetPointer());
    ASSERT_NE(volume, nullptr);
    const std::size_t n = image->GetPixelContainer()->Size();
    ASSERT_EQ(volume->GetPixelContainer()->Size(), n);
    EXPECT_EQ(
      std::memcmp(volume->GetBufferPointer(), image->GetBufferPointer(), n * sizeof(*image->GetBufferPointer())), 0)
      << "the kept volume's voxels differ from the stored read's";
  });
}

/** The stored read of `dir`, checked against the float series read: same grid, the same
 * voxels bit for bit. Returns the stored image. */
itk::ImageBase<3>::Pointer
ExpectSameAsFloatSeriesRead(const std::string & dir)
{
  const itk::DicomSeriesSlices series = Checked(dir);
  itk::ImageBase<3>::Pointer   stored = itk::ReadDicomSeriesPixels(series);
  FloatImage::Pointer          reference = SeriesReadAsFloat(series.FileNames());
  EXPECT_EQ(stored->GetLargestPossibleRegion(), reference->GetLargestPossibleRegion());
  EXPECT_EQ(stored->GetOrigin(), reference->GetOrigin());
  EXPECT_EQ(stored->GetSpacing(), reference->GetSpacing());
  EXPECT_EQ(stored->GetDirection(), reference->GetDirection());
  itk::VisitCurveFiducialImage(stored, [&](const auto * image) {
    const std::size_t n = reference->GetPixelContainer()->Size();
    std::size_t       differ = 0;
    for (std::size_t i = 0; i < n; ++i)
    {
      const float a = static_cast<float>(image->GetBufferPointer()[i]), b = reference->GetBufferPointer()[i];
      differ += std::memcmp(&a, &b, sizeof a) != 0;
    }
    EXPECT_EQ(differ, 0u) << "of " << n << " voxels";
  });
  ExpectStreamedSameAsStored(series, stored);
  ExpectKeptSameAsStored(series, stored);
  return stored;
}

void
SetPixelRepresentation(const std::string & dir, std::uint16_t representation)
{
  for (const std::string & f : FilesIn(dir))
  {
    EditDicom(f, [&](gdcm::DataSet & ds) { SetUS(ds, 0x0028, 0x0103, representation); });
  }
}
} // namespace

TEST(DicomSeriesPixels, SignedCTWithInterceptReadsAsShortInHounsfieldUnits)
{
  // The phantom stores HU + 1024 in signed 16 bits: GDCMImageIO would widen to 32-bit int.
  itk::ImageBase<3>::Pointer image = ExpectSameAsFloatSeriesRead(PhantomSeries());
  EXPECT_TRUE(Is<short>(image));
  std::string intercept, thickness;
  EXPECT_TRUE(itk::ExposeMetaData<std::string>(image->GetMetaDataDictionary(), "0028|1052", intercept));
  EXPECT_EQ(std::stod(intercept), -1024.0);
  EXPECT_TRUE(itk::ExposeMetaData<std::string>(image->GetMetaDataDictionary(), "0018|0050", thickness));
}

TEST(DicomSeriesPixels, UnsignedStoredWithNegativeInterceptReadsAsShort)
{
  const std::string dir = CopyOf(PhantomSeries(), "pixels-unsigned-ct");
  SetPixelRepresentation(dir, 0); // the stored values are ≥ 0: the same numbers, unsigned
  EXPECT_TRUE(Is<short>(ExpectSameAsFloatSeriesRead(dir)));
}

TEST(DicomSeriesPixels, UnsignedStoredWithoutRescaleReadsAsUnsignedShort)
{
  const std::string dir = CopyOf(PhantomSeries(), "pixels-unsigned-mr");
  for (const std::string & f : FilesIn(dir))
  {
    EditDicom(f, [&](gdcm::DataSet & ds) {
      SetUS(ds, 0x0028, 0x0103, 0);
      Remove(ds, 0x0028, 0x1052);
      Remove(ds, 0x0028, 0x1053);
    });
  }
  EXPECT_TRUE(Is<unsigned short>(ExpectSameAsFloatSeriesRead(dir)));
}

TEST(DicomSeriesPixels, OneSliceWithANonIntegerSlopeMakesTheVolumeFloat)
{
  for (const std::size_t k : { 0, 3, 7 }) // first, middle, last slice of the sorted series
  {
    const std::string dir = CopyOf(PhantomSeries(), "pixels-slope-" + std::to_string(k));
    EditDicom(Checked(dir).slices[k].file, [&](gdcm::DataSet & ds) { SetText(ds, 0x0028, 0x1053, "0.37"); });
    EXPECT_TRUE(Is<float>(ExpectSameAsFloatSeriesRead(dir))) << k;
  }
}

namespace
{
/** A copy of the phantom whose slice 5 has the intercept that puts its brightest voxel at `top`. */
std::string
SliceTopping(int top, const std::string & name)
{
  const std::string dir = CopyOf(PhantomSeries(), name);
  EditDicom(Checked(dir).slices[5].file, [&](gdcm::DataSet & ds) {
    const std::string pixels = ValueOf(ds, 0x7FE0, 0x0010);
    std::int16_t      brightest = std::numeric_limits<std::int16_t>::min();
    for (std::size_t i = 0; i + 1 < pixels.size(); i += 2)
    {
      std::int16_t v;
      std::memcpy(&v, pixels.data() + i, 2);
      brightest = std::max(brightest, v);
    }
    SetText(ds, 0x0028, 0x1052, std::to_string(top - brightest));
  });
  return dir;
}
} // namespace

TEST(DicomSeriesPixels, ASliceWhoseValuesLeaveShortMakesTheVolumeFloat)
{
  EXPECT_TRUE(Is<short>(ExpectSameAsFloatSeriesRead(SliceTopping(32767, "pixels-range-top"))));
  EXPECT_TRUE(Is<float>(ExpectSameAsFloatSeriesRead(SliceTopping(32768, "pixels-range-past"))));
}

TEST(DicomSeriesPixels, IntegerSlopeStaysShortWhileInRange)
{
  const std::string dir = CopyOf(PhantomSeries(), "pixels-slope-two");
  for (const std::string & f : FilesIn(dir))
  {
    EditDicom(f, [&](gdcm::DataSet & ds) { SetText(ds, 0x0028, 0x1053, "2"); });
  }
  EXPECT_TRUE(Is<short>(ExpectSameAsFloatSeriesRead(dir)));
}

TEST(DicomSeriesPixels, ANegativeSlopeIsBoundedByTheStoredExtremesTheOtherWayRound)
{
  // The range check takes the rescaled stored minimum and maximum: with slope −1 the stored
  // maximum gives the smallest value. −(HU + 1024) fits short: it stays short, same voxels.
  const std::string dir = CopyOf(PhantomSeries(), "pixels-slope-negative");
  for (const std::string & f : FilesIn(dir))
  {
    EditDicom(f, [&](gdcm::DataSet & ds) {
      SetText(ds, 0x0028, 0x1053, "-1");
      SetText(ds, 0x0028, 0x1052, "0");
    });
  }
  itk::ImageBase<3>::Pointer image = ExpectSameAsFloatSeriesRead(dir);
  ASSERT_TRUE(Is<short>(image));
  const auto * pixels = dynamic_cast<const itk::Image<short, 3> *>(image.GetPointer());
  const auto   range =
    std::minmax_element(pixels->GetBufferPointer(), pixels->GetBufferPointer() + pixels->GetPixelContainer()->Size());
  EXPECT_LE(*range.second, 0) << "slope −1 of stored values ≥ 0";
  EXPECT_LT(*range.first, -1000) << "the stored maximum gives the smallest value";
}

TEST(DicomSeriesPixels, EightBitSlicesReadAsShort)
{
  const std::string dir = CopyOf(PhantomSeries(), "pixels-8bit");
  for (const std::string & f : FilesIn(dir))
  {
    EditDicom(f, [&](gdcm::DataSet & ds) {
      const std::string wide = ValueOf(ds, 0x7FE0, 0x0010);
      std::string       narrow(wide.size() / 2, '\0');
      for (std::size_t i = 0; i < narrow.size(); ++i)
      {
        std::int16_t v;
        std::memcpy(&v, wide.data() + 2 * i, 2);
        narrow[i] = static_cast<char>(std::min<int>(255, std::max<int>(0, v / 8)));
      }
      SetUS(ds, 0x0028, 0x0100, 8);
      SetUS(ds, 0x0028, 0x0101, 8);
      SetUS(ds, 0x0028, 0x0102, 7);
      SetUS(ds, 0x0028, 0x0103, 0);
      SetPixelData(ds, narrow);
    });
  }
  EXPECT_TRUE(Is<short>(ExpectSameAsFloatSeriesRead(dir)));
}

TEST(DicomSeriesPixels, ReportsProgressPerSliceAndNamesAFileThatNoLongerFits)
{
  const std::string      dir = CopyOf(PhantomSeries(), "pixels-progress");
  itk::DicomSeriesSlices series = Checked(dir);
  std::vector<float>     seen;
  auto                   command = itk::CStyleCommand::New();
  struct Log
  {
    std::vector<float> * seen;
  } log{ &seen };
  command->SetClientData(&log);
  command->SetCallback([](itk::Object * caller, const itk::EventObject &, void * data) {
    static_cast<Log *>(data)->seen->push_back(static_cast<const itk::ProcessObject *>(caller)->GetProgress());
  });
  itk::ReadDicomSeriesPixels(series, command);
  ASSERT_EQ(seen.size(), series.slices.size());
  EXPECT_FLOAT_EQ(seen.back(), 1.0f);
  EXPECT_TRUE(std::is_sorted(seen.begin(), seen.end()));

  // A file changed after the check (half its rows): refused by name, not read past its end.
  const std::string changed = series.slices[4].file;
  EditDicom(changed, [&](gdcm::DataSet & ds) {
    const std::string pixels = ValueOf(ds, 0x7FE0, 0x0010);
    SetUS(ds, 0x0028, 0x0010, 18);
    SetPixelData(ds, pixels.substr(0, pixels.size() / 2));
  });
  try
  {
    itk::ReadDicomSeriesPixels(series);
    ADD_FAILURE() << "a slice of another size was read";
  }
  catch (const itk::ExceptionObject & e)
  {
    EXPECT_NE(std::string(e.GetDescription()).find(changed), std::string::npos) << e.GetDescription();
  }
}

TEST(DicomSeriesPixels, TheReaderKeepsTheStoredTypeAndTheFloatReadStaysFloat)
{
  itk::ImageBase<3>::Pointer stored = itk::ReadCurveFiducialImageInStoredType(PhantomSeries());
  EXPECT_TRUE(Is<short>(stored));
  EXPECT_EQ(itk::SliceFiles(stored).size(), 8u);
  itk::CurveFiducialImageType::Pointer asFloat = itk::ReadCurveFiducialImage(PhantomSeries());
  EXPECT_EQ(itk::SliceFiles(asFloat), itk::SliceFiles(stored));
  const auto * s = dynamic_cast<const itk::Image<short, 3> *>(stored.GetPointer());
  for (std::size_t i = 0; i < asFloat->GetPixelContainer()->Size(); ++i)
  {
    ASSERT_EQ(asFloat->GetBufferPointer()[i], static_cast<float>(s->GetBufferPointer()[i])) << i;
  }
}
