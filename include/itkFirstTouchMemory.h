/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkFirstTouchMemory_h
#define itkFirstTouchMemory_h

#include <cstddef>
#include <cstdint>
#include <new>
#include <type_traits>
#include <utility>

#if defined(__linux__)
#  include <sys/mman.h>
#endif

namespace itk
{
/** Large buffers whose pages are touched for the first time: on Linux backed by 2 MiB pages
 * (transparent huge pages, asked for with madvise(MADV_HUGEPAGE)), where first-touching fresh
 * 4 KiB pages costs a page fault each (0.23 s of CPU for 100 MiB on a VM, 0.006 s with 2 MiB
 * pages). Elsewhere, or when the kernel says no, plain pages: nothing else changes.
 * \ingroup CurveFiducialRegistration */
namespace FirstTouchMemory
{
constexpr std::size_t HugePage = std::size_t(2) << 20;

/** Asks for 2 MiB pages on the whole 2 MiB pages inside [p, p + bytes), before they are
 * first touched; a refusal (a kernel without THP, THP 'never') changes nothing. */
inline void
AdviseHugePages(void * p, std::size_t bytes) noexcept
{
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  const std::uintptr_t begin = (reinterpret_cast<std::uintptr_t>(p) + HugePage - 1) & ~(HugePage - 1);
  const std::uintptr_t end = (reinterpret_cast<std::uintptr_t>(p) + bytes) & ~(HugePage - 1);
  if (end > begin)
  {
    ::madvise(reinterpret_cast<void *>(begin), end - begin, MADV_HUGEPAGE);
  }
#else
  (void)p;
  (void)bytes;
#endif
}

/** Requests from this size on get whole 2 MiB pages of their own (at most half of it unused). */
constexpr std::size_t LargeBlock = std::size_t(1) << 20;

/** `bytes` of uninitialised memory; from LargeBlock on, 2 MiB-aligned and rounded up to whole
 * 2 MiB pages advised as huge (Linux), so its first touch costs one fault per 2 MiB. */
inline void *
Allocate(std::size_t bytes)
{
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  if (bytes >= LargeBlock)
  {
    const std::size_t rounded = (bytes + HugePage - 1) & ~(HugePage - 1);
    void * p = ::operator new(rounded, std::align_val_t(HugePage));
    AdviseHugePages(p, rounded);
    return p;
  }
#endif
  return ::operator new(bytes);
}

/** Frees what Allocate(bytes) gave. */
inline void
Free(void * p, std::size_t bytes) noexcept
{
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  if (bytes >= LargeBlock)
  {
    ::operator delete(p, std::align_val_t(HugePage));
    return;
  }
#endif
  (void)bytes;
  ::operator delete(p);
}
} // namespace FirstTouchMemory

/** \class FirstTouchAllocator
 * \brief A std::vector allocator for per-pixel work buffers: large ones on 2 MiB pages
 * (FirstTouchMemory::Allocate, advised before the first touch), and resize(n) leaves new
 * elements of trivial types uninitialised (resize(n, value) still fills), for buffers every
 * user writes before reading.
 * \ingroup CurveFiducialRegistration */
template <typename T>
class FirstTouchAllocator
{
public:
  using value_type = T;

  FirstTouchAllocator() = default;
  template <typename U>
  FirstTouchAllocator(const FirstTouchAllocator<U> &) noexcept
  {}

  T *
  allocate(std::size_t n)
  {
    return static_cast<T *>(FirstTouchMemory::Allocate(n * sizeof(T)));
  }
  void
  deallocate(T * p, std::size_t n) noexcept
  {
    FirstTouchMemory::Free(p, n * sizeof(T));
  }

  /** Default-initialisation: no zero fill of trivial types. */
  template <typename U>
  void
  construct(U * p) noexcept(std::is_nothrow_default_constructible<U>::value)
  {
    ::new (static_cast<void *>(p)) U;
  }
  template <typename U, typename... TArgs>
  void
  construct(U * p, TArgs &&... args)
  {
    ::new (static_cast<void *>(p)) U(std::forward<TArgs>(args)...);
  }

  template <typename U>
  bool
  operator==(const FirstTouchAllocator<U> &) const noexcept
  {
    return true;
  }
  template <typename U>
  bool
  operator!=(const FirstTouchAllocator<U> &) const noexcept
  {
    return false;
  }
};

/** image->Allocate() without initialising the pixels, the buffer advised onto 2 MiB pages
 * before any is touched: for a volume every pixel of which is written next. ITK's container
 * allocates with new[] (an mmap of its own for a volume; its interior is 2 MiB-aligned). */
template <typename TImage>
void
AllocateForFirstTouch(TImage * image)
{
  image->Allocate(false);
  FirstTouchMemory::AdviseHugePages(image->GetBufferPointer(),
                                    image->GetPixelContainer()->Size() * sizeof(typename TImage::PixelType));
}

} // namespace itk

#endif
