find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
puppetsearch_module(server ps_app ps_device PkgConfig::HTTPLIB Threads::Threads nlohmann_json::nlohmann_json)
