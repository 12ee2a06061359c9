puppetsearch_module(app ps_index ps_io ps_segment ps_retrieval ps_puppet ps_device Threads::Threads nlohmann_json::nlohmann_json)
