// BVH (Biovision hierarchy) reader and writer.
//
// Reader: HIERARCHY / ROOT / JOINT / End Site, OFFSET, CHANNELS with 3 or 6 channels
// per joint, rotation channels in any order (position channels, if any, first),
// MOTION with Frames and Frame Time at any rate; \n, \r\n or
// \r line ends; spaces or tabs. Rotation channels listed "A B C" give the local
// rotation R_A * R_B * R_C. Position channels replace the offset's components
// (as most tools read them). Lengths are converted to metres.
//
// Writer: every joint with rotation channels "Zrotation Xrotation Yrotation", the
// root and every translated joint also with "Xposition Yposition Zposition" first;
// lengths in centimetres; End Sites for the skeleton's end-site joints.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

#include "core/error.hpp"
#include "io/read_options.hpp"
#include "skeleton/clip.hpp"

namespace ps {

// The frame times (seconds) a motion file may declare: 10000 fps down to 0.1 fps.
// Anything else (0, negative, not finite, 1e308) is a located error: such a rate
// would make resampling allocate without bound. The writer's frame times stay inside
// (convert --fps takes 0.1 to 10000).
constexpr double kMinFrameTimeS = 1e-4;
constexpr double kMaxFrameTimeS = 10.0;
// True if 1 / fps is such a frame time (with a little slack for printed rounding).
bool frame_rate_in_range(double fps);

Expected<Clip> parse_bvh(std::string_view text, const std::string& file_name,
                         const ReadOptions& options = {});
Expected<Clip> read_bvh(const std::filesystem::path& path, const ReadOptions& options = {});

// Metres per unit for a rest pose whose extent along its longest axis is given in file
// units: whichever of metres, centimetres, millimetres and inches makes the figure
// closest to 1.7 m.
double guess_bvh_unit_m(double rest_height_units);

std::string format_bvh(const Clip& clip);
// Writes atomically (temporary file, then rename).
Status write_bvh(const Clip& clip, const std::filesystem::path& path);

}  // namespace ps
