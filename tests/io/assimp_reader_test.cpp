// The assimp reader on small hand-made files: a Collada file in centimetres and Z-up
// (assimp's Collada and binary FBX exports do not read back in assimp 5.2, so Collada
// is tested by hand and binary FBX only as bad input), FBX units and axes (an ASCII FBX
// of ours with its GlobalSettings edited), a glTF with two animations, and truncated
// or corrupt files of every format: located errors, never a crash.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "core/file.hpp"
#include "io/assimp_reader.hpp"
#include "io/motion_file.hpp"
#include "io/motion_writer.hpp"
#include "skeleton/kinematics.hpp"

namespace ps {
namespace {

namespace fs = std::filesystem;

fs::path scratch_dir() {
  static const fs::path dir = [] {
    const fs::path d = fs::temp_directory_path() / fmt::format("ps_assimp_reader_{}", ::getpid());
    fs::remove_all(d);
    fs::create_directories(d);
    return d;
  }();
  return dir;
}

fs::path write_scratch(const std::string& name, const std::string& contents) {
  const fs::path path = scratch_dir() / name;
  EXPECT_TRUE(write_file_atomic(path, contents));
  return path;
}

std::vector<Vec3> positions(const Clip& clip, int frame) {
  std::vector<Vec3> world(static_cast<std::size_t>(clip.joint_count()));
  std::vector<Quat> rotations(world.size());
  forward_kinematics(clip, frame, world, rotations);
  return world;
}

Vec3 joint_at(const Clip& clip, int frame, const std::string& name) {
  const auto j = clip.skeleton->find(name);
  EXPECT_TRUE(j.has_value()) << name;
  return j ? positions(clip, frame)[static_cast<std::size_t>(*j)] : Vec3::Constant(NAN);
}

// hip at 100 cm up (Z-up, centimetres), chest 10 cm along +X from it, head 5 cm
// further; the hip's matrix is keyed at 0, 0.5 and 1 s: moved 10 cm along +X, then
// also turned 90 degrees about the up axis (+Z).
std::string collada(bool animated) {
  const std::string animation = R"(
  <library_animations>
    <animation id="hip-anim">
      <source id="t"><float_array id="t-array" count="3">0 0.5 1</float_array>
        <technique_common><accessor source="#t-array" count="3" stride="1"><param name="TIME" type="float"/></accessor></technique_common></source>
      <source id="m"><float_array id="m-array" count="48">
        1 0 0 0  0 1 0 0  0 0 1 100  0 0 0 1
        1 0 0 10  0 1 0 0  0 0 1 100  0 0 0 1
        0 -1 0 20  1 0 0 0  0 0 1 100  0 0 0 1</float_array>
        <technique_common><accessor source="#m-array" count="3" stride="16"><param name="TRANSFORM" type="float4x4"/></accessor></technique_common></source>
      <source id="i"><Name_array id="i-array" count="3">LINEAR LINEAR LINEAR</Name_array>
        <technique_common><accessor source="#i-array" count="3" stride="1"><param name="INTERPOLATION" type="name"/></accessor></technique_common></source>
      <sampler id="s"><input semantic="INPUT" source="#t"/><input semantic="OUTPUT" source="#m"/><input semantic="INTERPOLATION" source="#i"/></sampler>
      <channel source="#s" target="hip/transform"/>
    </animation>
  </library_animations>)";
  return std::string(R"(<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="centimeter" meter="0.01"/><up_axis>Z_UP</up_axis></asset>)") +
         (animated ? animation : "") + R"(
  <library_visual_scenes>
    <visual_scene id="scene" name="scene">
      <node id="hip" name="hip" sid="hip" type="JOINT">
        <matrix sid="transform">1 0 0 0 0 1 0 0 0 0 1 100 0 0 0 1</matrix>
        <node id="chest" name="chest" sid="chest" type="JOINT">
          <matrix sid="transform">1 0 0 10 0 1 0 0 0 0 1 0 0 0 0 1</matrix>
          <node id="head" name="head" sid="head" type="JOINT">
            <matrix sid="transform">1 0 0 5 0 1 0 0 0 0 1 0 0 0 0 1</matrix>
          </node>
        </node>
      </node>
    </visual_scene>
  </library_visual_scenes>
  <scene><instance_visual_scene url="#scene"/></scene>
</COLLADA>
)";
}

// Collada Z-up centimetres (x, y, z) in our Y-up metres.
Vec3 from_z_up_cm(double x, double y, double z) { return Vec3(x, z, -y) * 0.01; }

TEST(AssimpReader, ColladaUnitsUpAxisAndKeyRate) {
  const fs::path file = write_scratch("three.dae", collada(true));
  auto clip = read_motion(file);
  ASSERT_TRUE(clip) << clip.error().describe();
  EXPECT_EQ(clip->format, "collada");
  EXPECT_EQ(clip->source, file.string());
  EXPECT_DOUBLE_EQ(clip->fps, 2.0);  // keys every 0.5 s
  ASSERT_EQ(clip->frames, 3);
  ASSERT_EQ(clip->joint_count(), 3);
  EXPECT_EQ(clip->skeleton->joint_name(0), "hip");
  EXPECT_TRUE(clip->skeleton->is_end_site(2));
  EXPECT_EQ(clip->translated_joints, std::vector<int>{0});
  EXPECT_TRUE(joint_at(*clip, 0, "hip").isApprox(from_z_up_cm(0, 0, 100), 1e-6));
  EXPECT_TRUE(joint_at(*clip, 0, "head").isApprox(from_z_up_cm(15, 0, 100), 1e-6));
  EXPECT_TRUE(joint_at(*clip, 1, "chest").isApprox(from_z_up_cm(20, 0, 100), 1e-6));
  // Turned about the up axis: +X becomes +Y (Z-up), which is -Z in Y-up.
  EXPECT_TRUE(joint_at(*clip, 2, "hip").isApprox(from_z_up_cm(20, 0, 100), 1e-6));
  EXPECT_TRUE(joint_at(*clip, 2, "head").isApprox(from_z_up_cm(20, 15, 100), 1e-6))
      << joint_at(*clip, 2, "head").transpose();
}

TEST(AssimpReader, NoAnimationSaysSo) {
  const fs::path file = write_scratch("still.dae", collada(false));
  auto clip = read_motion(file);
  ASSERT_FALSE(clip);
  EXPECT_EQ(clip.error().file, file.string());
  EXPECT_EQ(clip.error().kind, ErrorKind::bad_input);
  EXPECT_NE(clip.error().message.find("no animation"), std::string::npos) << clip.error().message;
}

// Two animations of the same two nodes: "walk" moves the hip 1 m along +X, "jump"
// 0.5 m up and back, keys at 0, 0.5 and 1 s (buffer embedded).
const char* const kTwoAnimations =
    R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],"nodes":[{"name":"hip","translation":[0,1,0],"children":[1]},{"name":"chest","translation":[0,0.1,0]}],"buffers":[{"byteLength":84,"uri":"data:application/octet-stream;base64,AAAAAAAAAD8AAIA/AAAAAAAAgD8AAAAAAAAAPwAAgD8AAAAAAACAPwAAgD8AAAAAAAAAAAAAgD8AAAAAAAAAAAAAwD8AAAAAAAAAAAAAgD8AAAAA"}],"bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":12},{"buffer":0,"byteOffset":12,"byteLength":36},{"buffer":0,"byteOffset":48,"byteLength":36}],"accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"SCALAR","min":[0],"max":[1]},{"bufferView":1,"componentType":5126,"count":3,"type":"VEC3"},{"bufferView":2,"componentType":5126,"count":3,"type":"VEC3"}],"animations":[{"name":"walk","samplers":[{"input":0,"output":1}],"channels":[{"sampler":0,"target":{"node":0,"path":"translation"}}]},{"name":"jump","samplers":[{"input":0,"output":2}],"channels":[{"sampler":0,"target":{"node":0,"path":"translation"}}]}]})";

TEST(AssimpReader, AnimationsByNumberNameAndAddress) {
  const fs::path file = write_scratch("two.gltf", kTwoAnimations);
  auto count = count_animations(file);
  ASSERT_TRUE(count) << count.error().describe();
  EXPECT_EQ(*count, 2);
  auto first = read_motion(file);
  ASSERT_TRUE(first) << first.error().describe();
  EXPECT_EQ(first->format, "gltf");
  EXPECT_EQ(first->frames, 3);
  EXPECT_TRUE(joint_at(*first, 2, "chest").isApprox(Vec3(1, 1.1, 0), 1e-6));
  // "FILE#1" is the second animation, as import stores it.
  EXPECT_EQ(animation_address(file, 1).string(), file.string() + "#1");
  auto second = read_motion(animation_address(file, 1));
  ASSERT_TRUE(second) << second.error().describe();
  EXPECT_EQ(second->source, file.string() + "#1");
  EXPECT_TRUE(joint_at(*second, 1, "chest").isApprox(Vec3(0, 1.6, 0), 1e-6));
  ReadOptions by_name;
  by_name.animation = "jump";
  auto named = read_motion(file, by_name);
  ASSERT_TRUE(named);
  EXPECT_TRUE(joint_at(*named, 1, "hip").isApprox(Vec3(0, 1.5, 0), 1e-6));
  by_name.animation = "run";
  auto missing = read_motion(file, by_name);
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.error().kind, ErrorKind::usage);
  EXPECT_NE(missing.error().message.find("'walk', 'jump'"), std::string::npos) << missing.error().message;
  auto beyond = read_motion(animation_address(file, 2));
  ASSERT_FALSE(beyond);
  EXPECT_NE(beyond.error().message.find("no animation 2 (it has 2"), std::string::npos) << beyond.error().message;
}

TEST(AssimpReader, AnimationAddressOnlyForAssimpFiles) {
  EXPECT_EQ(split_animation_address("a/b.glb#12").animation, 12);
  EXPECT_EQ(split_animation_address("a/b.glb#12").file, fs::path("a/b.glb"));
  EXPECT_EQ(split_animation_address("a/b.FBX#0").animation, 0);
  EXPECT_FALSE(split_animation_address("a/b.bvh#1").animation);
  EXPECT_FALSE(split_animation_address("a/b.glb#x").animation);
  EXPECT_FALSE(split_animation_address("a/b.glb#").animation);
  EXPECT_FALSE(split_animation_address("a/b.glb").animation);
}

// A two-joint clip written as our ASCII FBX, then its GlobalSettings edited.
std::string small_fbx() {
  RawSkeleton raw;
  raw.name = "small";
  raw.add("hip", -1, Vec3(0, 1, 0));
  raw.add("chest", 0, Vec3(0.2, 0.1, 0));
  raw.add("chest_end", 1, Vec3(0, 0.3, 0), true);
  Clip clip;
  clip.skeleton = std::make_shared<const Skeleton>(*Skeleton::build(raw));
  clip.fps = 10;
  clip.frames = 2;
  clip.translated_joints = {0};
  clip.rotations.assign(6, Quat::Identity());
  clip.translations = {Vec3(0, 1, 0), Vec3(0.5, 1, 0)};
  const fs::path file = scratch_dir() / "small.fbx";
  EXPECT_TRUE(write_motion(clip, file, MotionFormat::fbx));
  auto text = read_file(file);
  EXPECT_TRUE(text);
  return text ? *text : std::string();
}

std::string set_fbx_property(std::string text, const std::string& name, const std::string& value) {
  const std::string key = "\"" + name + "\", ";
  const auto at = text.find(key);
  EXPECT_NE(at, std::string::npos) << name;
  if (at == std::string::npos) return text;
  const auto line_end = text.find('\n', at);
  const auto last_comma = text.rfind(", ", line_end);
  text.replace(last_comma + 2, line_end - last_comma - 2, value);
  return text;
}

TEST(AssimpReader, FbxUnitScaleFactorAndUpAxis) {
  const std::string fbx = small_fbx();
  auto plain = read_motion(write_scratch("plain.fbx", fbx));
  ASSERT_TRUE(plain) << plain.error().describe();
  EXPECT_EQ(plain->format, "fbx");
  EXPECT_DOUBLE_EQ(plain->fps, 10.0);
  ASSERT_EQ(plain->frames, 2);
  EXPECT_TRUE(joint_at(*plain, 1, "chest_end").isApprox(Vec3(0.7, 1.4, 0), 1e-6));
  // The same numbers in inches (2.54 cm per unit): everything 0.0254 / 0.01 as far.
  auto inches = read_motion(write_scratch("inches.fbx", set_fbx_property(fbx, "UnitScaleFactor", "2.54")));
  ASSERT_TRUE(inches) << inches.error().describe();
  EXPECT_TRUE(joint_at(*inches, 1, "chest_end").isApprox(Vec3(0.7, 1.4, 0) * 2.54, 1e-6));
  // Z up, -Y front (3ds Max): the file's +Z is our +Y and its -Y our +Z.
  std::string z_up = set_fbx_property(fbx, "UpAxis", "2");
  z_up = set_fbx_property(z_up, "FrontAxis", "1");
  z_up = set_fbx_property(z_up, "FrontAxisSign", "-1");
  auto turned = read_motion(write_scratch("zup.fbx", z_up));
  ASSERT_TRUE(turned) << turned.error().describe();
  // File (0.7, 1.4, 0) is 1.4 along file -front... file Y is -front: ours (x, z, -y).
  EXPECT_TRUE(joint_at(*turned, 1, "chest_end").isApprox(Vec3(0.7, 0, -1.4), 1e-6))
      << joint_at(*turned, 1, "chest_end").transpose();
  auto twice = read_motion(write_scratch("twice.fbx", set_fbx_property(fbx, "UpAxis", "0")));
  ASSERT_FALSE(twice);
  EXPECT_NE(twice.error().message.find("same axis twice"), std::string::npos) << twice.error().message;
}

// Truncated and corrupt files of every format: an error naming the file and saying
// what assimp said; never a crash or an empty message.
TEST(AssimpReader, TruncatedAndCorruptFilesGiveLocatedErrors) {
  const std::string fbx = small_fbx();
  const fs::path glb = scratch_dir() / "t.glb";
  {
    auto clip = read_motion(write_scratch("for_glb.gltf", kTwoAnimations));
    ASSERT_TRUE(clip);
    ASSERT_TRUE(write_motion(*clip, glb, MotionFormat::glb));
  }
  auto glb_bytes = read_file(glb);
  ASSERT_TRUE(glb_bytes);
  const std::string dae = collada(true);
  const std::string gltf = kTwoAnimations;
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"cut.fbx", fbx.substr(0, fbx.size() / 2)},
      {"cut.glb", glb_bytes->substr(0, glb_bytes->size() / 2)},
      {"cut.gltf", gltf.substr(0, gltf.size() / 2)},
      {"cut.dae", dae.substr(0, dae.size() / 2)},
      {"noise.fbx", "Kaydara FBX Binary  \x00\x1a\x00\xe8\x1c\x00\x00\xff\xff\xff\xff garbage"},
      {"noise.glb", std::string("glTF\x02\x00\x00\x00\xff\xff\x00\x00", 12) + "xx"},
      {"noise.gltf", "{\"asset\": 17}"},
      {"noise.dae", "<COLLADA><library_visual_scenes><visual_scene><node><matrix>1 2"},
      {"empty.glb", ""},
  };
  for (const auto& [name, bytes] : cases) {
    SCOPED_TRACE(name);
    const fs::path file = write_scratch(name, bytes);
    auto clip = read_motion(file);
    ASSERT_FALSE(clip);
    EXPECT_EQ(clip.error().file, file.string());
    EXPECT_FALSE(clip.error().message.empty());
    EXPECT_EQ(clip.error().kind, ErrorKind::bad_input) << clip.error().describe();
    auto parsed = parse_assimp(bytes, name);
    ASSERT_FALSE(parsed);
    EXPECT_EQ(parsed.error().file, name);
  }
  auto absent = read_motion(scratch_dir() / "absent.fbx");
  ASSERT_FALSE(absent);
  EXPECT_EQ(absent.error().kind, ErrorKind::io);
}

// Debian's assimp 5.2 dereferences null on this glTF (fuzz_assimp found it: a scene
// without nodes, channels without a target node). Files are read in a child process,
// so the crash is an error about the file, and the reading process goes on.
TEST(AssimpReader, AFileThatCrashesAssimpIsAnErrorAboutTheFile) {
  const fs::path source = fs::path(PUPPETSEARCH_SOURCE_DIR) / "fuzz" / "assimp-crashes" /
                          "scene-without-nodes-channels-without-target.gltf";
  auto bytes = read_file(source);
  ASSERT_TRUE(bytes) << bytes.error().describe();
  const fs::path file = write_scratch("crashes-assimp.gltf", *bytes);
  for (int attempt = 0; attempt < 2; ++attempt) {  // and the process reads on
    auto clip = read_motion(file);
    ASSERT_FALSE(clip);
    EXPECT_EQ(clip.error().kind, ErrorKind::bad_input);
    EXPECT_EQ(clip.error().file, file.string());
    EXPECT_NE(clip.error().message.find("crashed"), std::string::npos) << clip.error().describe();
  }
  auto counted = count_animations(file);
  ASSERT_FALSE(counted);
  EXPECT_NE(counted.error().message.find("crashed"), std::string::npos);
  // A good file still reads, and the same clip comes out of the child process.
  auto good = read_motion(write_scratch("good.gltf", kTwoAnimations));
  ASSERT_TRUE(good) << good.error().describe();
  EXPECT_GT(good->frames, 1);
}

}  // namespace
}  // namespace ps
