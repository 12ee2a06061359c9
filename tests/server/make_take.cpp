// Test tool for the browser test: fits a puppet take to frames [START, END) of a
// human clip (take_from_human_clip) and writes it as a take file.
// Usage: ps_make_take CLIP START END OUT.take.csv
#include <cstdio>
#include <string>

#include "io/motion_file.hpp"
#include "puppet/retarget.hpp"
#include "puppet/take_file.hpp"

int main(int argc, char** argv) {
  if (argc != 5) {
    std::fprintf(stderr, "usage: ps_make_take CLIP START END OUT.take.csv\n");
    return 2;
  }
  auto clip = ps::read_motion(argv[1]);
  if (!clip) {
    std::fprintf(stderr, "%s\n", clip.error().describe().c_str());
    return 3;
  }
  auto part = ps::slice(*clip, std::stoi(argv[2]), std::stoi(argv[3]));
  if (!part) {
    std::fprintf(stderr, "%s\n", part.error().describe().c_str());
    return 2;
  }
  auto take = ps::take_from_human_clip(*part);
  if (!take) {
    std::fprintf(stderr, "%s\n", take.error().describe().c_str());
    return 3;
  }
  if (auto written = ps::write_take(*take, argv[4]); !written) {
    std::fprintf(stderr, "%s\n", written.error().describe().c_str());
    return 4;
  }
  return 0;
}
