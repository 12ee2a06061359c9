// JSON to text that never throws on bad UTF-8. nlohmann's dump() throws
// type_error.316 on a string that is not UTF-8 (a Latin-1 joint name, a path or a
// description stored by an older build); every JSON the program prints or stores
// goes through json_text, which writes U+FFFD for such bytes instead.
#pragma once

#include <string>

#include <nlohmann/json_fwd.hpp>

namespace ps {

// value.dump(indent) with malformed UTF-8 replaced; indent -1 is compact.
std::string json_text(const nlohmann::json& value, int indent = -1);

}  // namespace ps
