find_package(SQLite3 REQUIRED)
puppetsearch_module(index ps_features ps_retrieval SQLite::SQLite3)
