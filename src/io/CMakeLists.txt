puppetsearch_module(io ps_skeleton)
# assimp stays private: only assimp_*.cpp include it.
target_link_libraries(ps_io PRIVATE assimp::assimp)
