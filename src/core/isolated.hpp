// Running a step in a child process, for libraries that can crash on malformed input
// (Debian's assimp 5.2 dereferences null on some glTF files): a crash, or a step that
// never ends, becomes an error naming the file instead of ending the whole program and
// whatever import or server it was part of.
#pragma once

#include <functional>
#include <string>

#include "core/error.hpp"

namespace ps {

// Forks; the child runs `work` and sends back the bytes it returns; the parent returns
// them. If the child dies by a signal, exits without answering, or runs past
// `timeout_s` (then it is killed), the result is a bad_input error about `file`
// saying so. `work` runs in a copy of this process: it must not rely on other threads
// (none run in the child) and should only read and compute. Under AddressSanitizer a
// process with other threads runs `work` in-process (its allocator is not fork-safe).
Expected<std::string> run_isolated(const std::function<std::string()>& work, const std::string& file,
                                   double timeout_s = 300.0);

}  // namespace ps
