// Writes that leave either the complete new file or nothing.
#pragma once

#include <functional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace keyfit {

// Writes `contents` to a temporary file next to `path` (created with the process's umask, as any
// new file; no process-wide state is changed), syncs it to disk, then renames it over `path`. On
// any failure the temporary is removed and `path` is untouched. Throws IoError when `path` is one
// of `inputs` (the same file, through any name) or when writing fails.
// `check`, when given, runs on the complete temporary file before the rename; if it throws, the
// temporary is removed and the exception passes on, so `path` is never replaced by a file that
// failed it.
void WriteFileAtomically(const std::string& path, std::string_view contents,
                         const std::vector<std::string>& inputs = {},
                         const std::function<void(const std::string& temporary)>& check = {});

// Several files that belong together (a .gltf and its .bin): every temporary is written and
// synced first, then each renamed over its path in order. A failure before the renames leaves
// every path untouched.
void WriteFilesAtomically(const std::vector<std::pair<std::string, std::string>>& files,
                          const std::vector<std::string>& inputs = {});

// Throws IoError when `output` and any of `inputs` name the same existing file.
void CheckNotAnInput(const std::string& output, const std::vector<std::string>& inputs);

}  // namespace keyfit
