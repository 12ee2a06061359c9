// Clips (or the error that prevented them) as bytes and back, to carry a reader's
// result out of the child process that ran it (core/isolated.hpp). Same program on
// both ends: native byte order and layout.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "core/error.hpp"
#include "skeleton/clip.hpp"

namespace ps {

std::string encode_clips(const Expected<std::vector<Clip>>& clips);
// `file` names the source in the error if the bytes are cut or malformed.
Expected<std::vector<Clip>> decode_clips(std::string_view bytes, const std::string& file);

}  // namespace ps
