/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef cfrFileUtilities_h
#define cfrFileUtilities_h

#include <functional>
#include <string>

namespace cfr
{
/** A name beside `path` to write to first and rename into place afterwards, so that no reader
 * ever sees a half-written file: `.cfr-tmp-<pid>-<n>-<file name>`, in the same directory (the
 * rename is atomic), unique within this process (n counts), ending in path's own file name
 * (ITK chooses a file format by its extension). The temporary of a temporary name keeps one
 * prefix: it is another temporary of the same final name.
 *
 * The name is registered as live: if the process receives SIGINT, SIGTERM or SIGHUP before
 * CommitTemporary or DiscardTemporary, a handler unlinks it (with async-signal-safe calls only)
 * and the process then dies of the signal as it would have. The handler is installed at the
 * first call, for each of those signals whose disposition is still the default (a host
 * application's own handler or an ignored signal is left alone). At most 64 names are live at
 * once; beyond that a name still works but is not removed on a signal. */
std::string
TemporarySibling(const std::string & path);

/** A directory beside `path`, created, to fill with files and then move into place (a series
 * of files that must appear whole or not at all): named as TemporarySibling names a file, and
 * live the same way: on SIGINT, SIGTERM or SIGHUP the handler removes the files in it and it
 * (not subdirectories). Throws std::runtime_error naming `path` when it cannot be created. */
std::string
TemporaryDirectorySibling(const std::string & path);

/** Remove a temporary directory with what is left in it (nothing, once its files were moved
 * into place or it was renamed) and forget it; never throws. */
void
ForgetTemporaryDirectory(const std::string & directory) noexcept;

/** Move `temporary` into place as `path`: the file's data is flushed to the disk (fsync), it is
 * renamed, and the directory holding it is flushed too, so that after a power loss `path` is
 * either the old file or the whole new one. On failure removes `temporary` and throws
 * std::runtime_error naming `path`. The temporary is no longer live afterwards. */
void
CommitTemporary(const std::string & temporary, const std::string & path);

/** Remove `temporary` (if it exists) and forget it; never throws. */
void
DiscardTemporary(const std::string & temporary) noexcept;

/** Makes any writer that takes a file name (ITK's, GDCM's) atomic: `write` writes the file it
 * is given, a TemporarySibling of `path`, which is then committed (CommitTemporary). If `write`
 * throws, the temporary is discarded and the exception passes on unchanged; a failed commit
 * throws std::runtime_error naming `path`. */
void
WriteThroughTemporary(const std::string & path, const std::function<void(const std::string & temporary)> & write);

/** Write `text` to `path` through TemporarySibling and CommitTemporary; throws
 * std::runtime_error naming the path. */
void
WriteFileAtomically(const std::string & path, const std::string & text);

/** Prepares the text of an input file for a parser: removes a leading UTF-8 byte-order mark (as
 * spreadsheet programs write) and returns an empty string, or, when the bytes are not UTF-8
 * text, what they are instead, for a message after the file's name: a NUL byte (with its line),
 * or a UTF-16/UTF-32 byte-order mark. */
std::string
PrepareTextInput(std::string & text);

} // namespace cfr

#endif
