puppetsearch_module(core fmt::fmt Threads::Threads nlohmann_json::nlohmann_json)
