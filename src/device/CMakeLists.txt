puppetsearch_module(device ps_puppet Threads::Threads nlohmann_json::nlohmann_json)
