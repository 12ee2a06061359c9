puppetsearch_module(retrieval ps_features)
target_include_directories(ps_retrieval SYSTEM PRIVATE "${HNSWLIB_INCLUDE_DIR}")
