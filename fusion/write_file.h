// Writing a whole output file atomically, as every writer of fusion does (writeTum too).
#pragma once

#include <string>
#include <string_view>

namespace fusion {

/// Writes `text` to `path` under a temporary name in the same folder, renamed onto `path` when
/// complete; on error nothing is created or changed and no temporary file is left. Throws
/// InputError "PATH: cannot write: REASON". (Implemented with writeTum's temporary file, in
/// fusion/pose_log_write.cpp.)
void writeTextFile(const std::string& path, std::string_view text);

}  // namespace fusion
