/*=========================================================================
 *  CurveFiducialRegistration — the work buffers and volumes allocated for their first touch
 *  large ones on 2 MiB pages advised before any page is touched, no zero fill
 *  where every value is written next, the values kept as a plain allocation keeps them.
 *=========================================================================*/
#include "itkFirstTouchMemory.h"
#include "itkImage.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace
{
/** The VmFlags of the mapping holding `p` in /proc/self/smaps ("" if none is found). */
std::string
VmFlagsOf(const void * p)
{
  std::ifstream smaps("/proc/self/smaps");
  const auto    address = reinterpret_cast<std::uintptr_t>(p);
  bool          inside = false;
  for (std::string line; std::getline(smaps, line);)
  {
    std::uintptr_t     begin = 0, end = 0;
    char               dash = 0;
    std::istringstream header(line); // a mapping's first line: "begin-end perms offset ..."
    if (line.find("VmFlags:") == 0)
    {
      if (inside)
      {
        return line;
      }
    }
    else if (header >> std::hex >> begin >> dash >> end && dash == '-' && line.find(':') > line.find(' '))
    {
      inside = begin <= address && address < end;
    }
  }
  return "";
}

bool
KernelHasTransparentHugePages()
{
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  std::ifstream enabled("/sys/kernel/mm/transparent_hugepage/enabled");
  std::string   modes;
  std::getline(enabled, modes);
  return modes.find("[never]") == std::string::npos && !modes.empty();
#else
  return false;
#endif
}
} // namespace

TEST(FirstTouchMemory, ALargeWorkBufferIsOnWholeAdvisedHugePagesAndKeepsItsValues)
{
  using Buffer = std::vector<float, itk::FirstTouchAllocator<float>>;
  const std::size_t n = 3 * (std::size_t(1) << 20) / sizeof(float) + 5; // 3 MiB and a bit: two huge pages
  Buffer            v(n, 2.5f);                                         // an explicit value still fills
  for (std::size_t i = 0; i < n; ++i)
  {
    ASSERT_EQ(v[i], 2.5f) << i;
  }
  for (std::size_t i = 0; i < n; ++i)
  {
    v[i] = float(i % 1000);
  }
  v.resize(n + 100); // grows: the old values move over (the new ones are left unset)
  for (std::size_t i = 0; i < n; ++i)
  {
    ASSERT_EQ(v[i], float(i % 1000)) << i;
  }
  std::fill(v.begin() + n, v.end(), -1.0f); // unset floats could be NaN, never equal to themselves
  Buffer copy = v;
  EXPECT_EQ(copy, v);
  if (!KernelHasTransparentHugePages())
  {
    GTEST_SKIP() << "no transparent huge pages here: plain pages, nothing to check";
  }
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(v.data()) % itk::FirstTouchMemory::HugePage, 0u);
  EXPECT_NE(VmFlagsOf(v.data()).find(" hg"), std::string::npos) << VmFlagsOf(v.data());
  EXPECT_NE(VmFlagsOf(v.data() + n).find(" hg"), std::string::npos) << VmFlagsOf(v.data() + n);
}

TEST(FirstTouchMemory, ASmallWorkBufferIsAPlainAllocation)
{
  std::vector<int, itk::FirstTouchAllocator<int>> v(1000, 7);
  for (int x : v)
  {
    ASSERT_EQ(x, 7);
  }
  v.assign(10, -1);
  EXPECT_EQ(v, (std::vector<int, itk::FirstTouchAllocator<int>>(10, -1)));
}

TEST(FirstTouchMemory, APlainAllocationIsNotAdvisedSoTheCheckAboveTellsThemApart)
{
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  // A mapping of its own, never advised: not through malloc, whose arenas a checker (valgrind)
  // may share with the advised buffers above.
  const std::size_t bytes = std::size_t(8) << 20;
  void *            plain = ::mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  ASSERT_NE(plain, MAP_FAILED);
  static_cast<char *>(plain)[bytes / 2] = 1;
  const std::string flags = VmFlagsOf(static_cast<char *>(plain) + bytes / 2);
  ::munmap(plain, bytes);
  EXPECT_NE(flags.find("VmFlags:"), std::string::npos) << "its mapping is not found in /proc/self/smaps";
  EXPECT_EQ(flags.find(" hg"), std::string::npos) << flags;
#else
  GTEST_SKIP() << "no madvise(MADV_HUGEPAGE) here: nothing to tell apart";
#endif
}

TEST(FirstTouchMemory, AVolumeIsAllocatedUninitialisedWithItsInteriorAdvisedOntoHugePages)
{
  using ImageType = itk::Image<short, 3>;
  auto image = ImageType::New();
  image->SetRegions(ImageType::SizeType{ { 512, 512, 20 } }); // 10 MiB
  itk::AllocateForFirstTouch(image.GetPointer());
  ASSERT_NE(image->GetBufferPointer(), nullptr);
  ASSERT_EQ(image->GetPixelContainer()->Size(), 512u * 512u * 20u);
  image->FillBuffer(-3); // every page writable, the container freeing with delete[] at the end
  EXPECT_EQ(image->GetPixel({ { 511, 511, 19 } }), -3);
  if (!KernelHasTransparentHugePages())
  {
    GTEST_SKIP() << "no transparent huge pages here: plain pages, nothing to check";
  }
  const short * middle = image->GetBufferPointer() + image->GetPixelContainer()->Size() / 2;
  EXPECT_NE(VmFlagsOf(middle).find(" hg"), std::string::npos) << VmFlagsOf(middle);
}
