/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrFileUtilities.h"

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <stdexcept>

#include <dirent.h>
#include <fcntl.h>
#include <sys/syscall.h>
#include <unistd.h>

namespace cfr
{
namespace
{
namespace fs = std::filesystem;

constexpr const char * Prefix = ".cfr-tmp-";

// The live temporaries, in storage a signal handler may read: a slot is Live only while its path
// is complete, and a handler touches Live slots only.
constexpr std::size_t SlotCount = 64;
constexpr std::size_t SlotPathSize = 4096;
enum SlotState : int
{
  Free = 0,
  Busy = 1, // being written or checked by normal code
  Live = 2
};
struct Slot
{
  std::atomic<int> state{ Free };
  bool             directory = false; // set before the slot goes Live
  char             path[SlotPathSize];
};
static_assert(std::atomic<int>::is_always_lock_free, "the signal handler needs lock-free atomics");
Slot                       g_Slots[SlotCount];
std::atomic<unsigned long> g_Counter{ 0 };

const int CleanupSignals[] = { SIGINT, SIGTERM, SIGHUP };

// A temporary directory's files, then the directory, with system calls only (no allocation):
// the directory is read with getdents64, twice, as removing entries while reading may skip some.
void
RemoveDirectoryInHandler(const char * path)
{
#ifdef __linux__
  for (int pass = 0; pass < 2; ++pass)
  {
    const int fd = ::open(path, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd < 0)
    {
      return;
    }
    alignas(struct dirent64) char entries[4096];
    long                          n;
    while ((n = ::syscall(SYS_getdents64, fd, entries, sizeof entries)) > 0)
    {
      for (long at = 0; at < n;)
      {
        const auto * entry = reinterpret_cast<const struct dirent64 *>(entries + at);
        if (std::strcmp(entry->d_name, ".") != 0 && std::strcmp(entry->d_name, "..") != 0)
        {
          ::unlinkat(fd, entry->d_name, 0);
        }
        at += entry->d_reclen;
      }
    }
    ::close(fd);
  }
#endif
  ::rmdir(path);
}

extern "C" void
RemoveLiveTemporaries(int signal)
{
  for (Slot & slot : g_Slots)
  {
    if (slot.state.load() == Live)
    {
      if (slot.directory)
      {
        RemoveDirectoryInHandler(slot.path);
      }
      else
      {
        ::unlink(slot.path);
      }
    }
  }
  // Then die of the signal, as without this handler (it is delivered when the handler returns).
  struct sigaction fallback = {};
  fallback.sa_handler = SIG_DFL;
  sigemptyset(&fallback.sa_mask);
  ::sigaction(signal, &fallback, nullptr);
  ::raise(signal);
}

void
InstallCleanupHandler()
{
  static std::once_flag once;
  std::call_once(once, [] {
    struct sigaction action = {};
    action.sa_handler = RemoveLiveTemporaries;
    sigemptyset(&action.sa_mask);
    for (int s : CleanupSignals)
    {
      sigaddset(&action.sa_mask, s); // one cleanup at a time
    }
    for (int s : CleanupSignals)
    {
      struct sigaction current = {};
      if (::sigaction(s, nullptr, &current) == 0 && !(current.sa_flags & SA_SIGINFO) && current.sa_handler == SIG_DFL)
      {
        ::sigaction(s, &action, nullptr);
      }
    }
  });
}

// Frees the slots whose file is gone (removed by a caller that did not call DiscardTemporary).
void
ReclaimVanishedSlots()
{
  for (Slot & slot : g_Slots)
  {
    int expected = Live;
    if (slot.state.compare_exchange_strong(expected, Busy))
    {
      const bool gone = ::access(slot.path, F_OK) != 0 && errno == ENOENT;
      slot.state.store(gone ? Free : Live);
    }
  }
}

void
Register(const std::string & name, bool directory = false)
{
  if (name.size() >= SlotPathSize)
  {
    return; // still usable, only not removed on a signal
  }
  for (int pass = 0; pass < 2; ++pass)
  {
    for (Slot & slot : g_Slots)
    {
      int expected = Free;
      if (slot.state.compare_exchange_strong(expected, Busy))
      {
        std::memcpy(slot.path, name.c_str(), name.size() + 1);
        slot.directory = directory;
        slot.state.store(Live);
        return;
      }
    }
    ReclaimVanishedSlots();
  }
}

void
Unregister(const std::string & name)
{
  for (Slot & slot : g_Slots)
  {
    int expected = Live;
    if (slot.state.compare_exchange_strong(expected, Busy))
    {
      const bool same = name == slot.path;
      slot.state.store(same ? Free : Live);
      if (same)
      {
        return;
      }
    }
  }
}

// "name" without our prefix ".cfr-tmp-<pid>-<n>-", so a temporary's temporary has one prefix.
std::string
FinalName(const std::string & name)
{
  const std::size_t prefix = std::strlen(Prefix);
  if (name.compare(0, prefix, Prefix) != 0)
  {
    return name;
  }
  std::size_t i = prefix;
  for (int number = 0; number < 2; ++number)
  {
    const std::size_t digits = i;
    while (i < name.size() && std::isdigit(static_cast<unsigned char>(name[i])))
    {
      ++i;
    }
    if (i == digits || i >= name.size() || name[i] != '-')
    {
      return name;
    }
    ++i;
  }
  return name.substr(i);
}

std::string
ErrorText(int error)
{
  return std::strerror(error);
}

// fsync on a descriptor opened for reading is enough on Linux; EINVAL means "cannot be synced"
// (a pipe, some special file systems), which is not a failure of ours.
int
Sync(const std::string & path, int flags)
{
  const int fd = ::open(path.c_str(), flags | O_CLOEXEC);
  if (fd < 0)
  {
    return errno;
  }
  const int result = ::fsync(fd) == 0 || errno == EINVAL ? 0 : errno;
  ::close(fd);
  return result;
}

std::string
DirectoryOf(const std::string & path)
{
  const fs::path parent = fs::path(path).parent_path();
  return parent.empty() ? std::string(".") : parent.string();
}

std::string
SiblingName(const std::string & path)
{
  const fs::path    p(path);
  const std::string name = std::string(Prefix) + std::to_string(::getpid()) + "-" + std::to_string(++g_Counter) + "-" +
                           FinalName(p.filename().string());
  return (p.parent_path() / name).string();
}
} // namespace

std::string
TemporarySibling(const std::string & path)
{
  const std::string temporary = SiblingName(path);
  InstallCleanupHandler();
  Register(temporary);
  return temporary;
}

std::string
TemporaryDirectorySibling(const std::string & path)
{
  const std::string temporary = SiblingName(path);
  std::error_code   ec;
  if (!fs::create_directory(temporary, ec))
  {
    throw std::runtime_error(path + ": cannot create the directory " + temporary +
                             " beside it: " + (ec ? ec.message() : std::string("it exists")));
  }
  InstallCleanupHandler();
  Register(temporary, true);
  return temporary;
}

void
ForgetTemporaryDirectory(const std::string & directory) noexcept
{
  std::error_code ec;
  fs::remove_all(directory, ec); // nothing left once it was moved into place
  Unregister(directory);
}

void
DiscardTemporary(const std::string & temporary) noexcept
{
  ::unlink(temporary.c_str());
  Unregister(temporary);
}

void
CommitTemporary(const std::string & temporary, const std::string & path)
{
  if (const int error = Sync(temporary, O_RDONLY))
  {
    DiscardTemporary(temporary);
    throw std::runtime_error(path + ": cannot flush the written file to the disk: " + ErrorText(error));
  }
  if (::rename(temporary.c_str(), path.c_str()) != 0)
  {
    const int error = errno;
    DiscardTemporary(temporary);
    throw std::runtime_error(path + ": cannot move the written file into place: " + ErrorText(error));
  }
  Unregister(temporary);
  // The rename itself is durable only once the directory is flushed.
  if (const int error = Sync(DirectoryOf(path), O_RDONLY | O_DIRECTORY))
  {
    throw std::runtime_error(path + ": written, but its directory cannot be flushed to the disk: " + ErrorText(error));
  }
}

void
WriteThroughTemporary(const std::string & path, const std::function<void(const std::string & temporary)> & write)
{
  const std::string temporary = TemporarySibling(path);
  try
  {
    write(temporary);
  }
  catch (...)
  {
    DiscardTemporary(temporary);
    throw;
  }
  CommitTemporary(temporary, path);
}

void
WriteFileAtomically(const std::string & path, const std::string & text)
{
  const std::string temporary = TemporarySibling(path);
  const int         fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC | O_NOFOLLOW, 0666);
  if (fd < 0)
  {
    const int error = errno;
    DiscardTemporary(temporary);
    throw std::runtime_error(path + ": cannot write the file (" + ErrorText(error) +
                             "); check that its directory exists and is writable");
  }
  std::size_t written = 0;
  int         error = 0;
  while (written < text.size() && error == 0)
  {
    const ssize_t n = ::write(fd, text.data() + written, text.size() - written);
    if (n > 0)
    {
      written += static_cast<std::size_t>(n);
    }
    else if (n == 0 || errno != EINTR)
    {
      error = n == 0 ? EIO : errno;
    }
  }
  if (::close(fd) != 0 && error == 0)
  {
    error = errno;
  }
  if (error != 0)
  {
    DiscardTemporary(temporary);
    throw std::runtime_error(path + ": cannot write the file: " + ErrorText(error));
  }
  CommitTemporary(temporary, path);
}

std::string
PrepareTextInput(std::string & text)
{
  const auto startsWith = [&](const char * bytes, std::size_t n) {
    return text.size() >= n && text.compare(0, n, bytes, n) == 0;
  };
  if (startsWith("\xFF\xFE\0\0", 4) || startsWith("\0\0\xFE\xFF", 4))
  {
    return "is UTF-32 text; save it as UTF-8";
  }
  if (startsWith("\xFF\xFE", 2) || startsWith("\xFE\xFF", 2))
  {
    return "is UTF-16 text; save it as UTF-8";
  }
  if (startsWith("\xEF\xBB\xBF", 3))
  {
    text.erase(0, 3);
  }
  const std::size_t nul = text.find('\0');
  if (nul != std::string::npos)
  {
    const auto line = 1 + std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(nul), '\n');
    return "holds a NUL byte on line " + std::to_string(line) + " (byte " + std::to_string(nul + 1) +
           "): not a text file, or UTF-16 without a byte-order mark; save it as UTF-8 text";
  }
  return {};
}

} // namespace cfr
