// A scene as the service takes it (scene_input.h) and the field paths of scene sweeps
// (json_patch.h): the rules demd applies at submission and the worker again at lease.
#include "worker/scene/scene_input.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include "worker/scene/json.h"
#include "worker/scene/json_patch.h"

namespace dem::scene {
namespace {

// A scene with a mesh wall and an imported block, each naming a file.
constexpr char kScene[] = R"({
  "materials": [{"name": "m", "density": 2500, "shear_modulus": 1e6, "poisson_ratio": 0.25}],
  "templates": [{"name": "ball", "material": "m", "sphere": {"radius": 0.004}}],
  "walls": [
    {"name": "floor", "type": "plane", "material": "m", "point": [0, 0, 0], "normal": [0, 0, 1]},
    {"name": "chute", "type": "mesh", "material": "m", "stl": "meshes/chute.stl"}
  ],
  "insertion": [
    {"name": "fill", "template": "ball", "count": 10, "seed": 3,
     "region": {"lo": [0, 0, 0.1], "hi": [0.1, 0.1, 0.2]}},
    {"name": "old", "file": "packing.csv"}
  ],
  "stages": {"run": {"time": 0.1}}
})";

const std::vector<std::pair<std::string, int64_t>> kFiles = {{"meshes/chute.stl", 100},
                                                             {"packing.csv", 50}};

std::string Message(const Status& s) { return s.ok() ? "(ok)" : s.message(); }

TEST(SceneInputTest, TheFilesASceneNamesAreListedByField) {
  Result<Scene> s = ValidateSceneInput(kScene, "scene", kFiles);
  ASSERT_TRUE(s.ok()) << s.status().message();
  const std::vector<NamedFile> named = NamedFiles(*s);
  ASSERT_EQ(named.size(), 2u);
  EXPECT_EQ(named[0].field, "walls[1].stl");
  EXPECT_EQ(named[0].path, "meshes/chute.stl");
  EXPECT_EQ(named[1].field, "insertion[1].file");
  EXPECT_EQ(named[1].path, "packing.csv");
}

TEST(SceneInputTest, EveryNamedFileMustBeAttachedAndNothingElse) {
  Status st = ValidateSceneInput(kScene, "scene", {{"meshes/chute.stl", 100}}).status();
  EXPECT_NE(Message(st).find("insertion[1].file names \"packing.csv\", which is not attached"),
            std::string::npos) << Message(st);
  std::vector<std::pair<std::string, int64_t>> extra = kFiles;
  extra.emplace_back("notes.txt", 3);
  st = ValidateSceneInput(kScene, "scene", extra).status();
  EXPECT_NE(Message(st).find("files[2].path = \"notes.txt\" is not named by the scene"),
            std::string::npos) << Message(st);
  std::vector<std::pair<std::string, int64_t>> twice = kFiles;
  twice.emplace_back("packing.csv", 50);
  st = ValidateSceneInput(kScene, "scene", twice).status();
  EXPECT_NE(Message(st).find("files[2].path = \"packing.csv\" is attached twice"),
            std::string::npos) << Message(st);
  // 32 MiB in all.
  std::vector<std::pair<std::string, int64_t>> big = {{"meshes/chute.stl", 20 << 20},
                                                      {"packing.csv", 13 << 20}};
  st = ValidateSceneInput(kScene, "scene", big).status();
  EXPECT_NE(Message(st).find("at most 33554432 (32 MiB)"), std::string::npos) << Message(st);
  EXPECT_TRUE(ValidateSceneInput(kScene, "scene",
                                 {{"meshes/chute.stl", 20 << 20}, {"packing.csv", 12 << 20}})
                  .ok());
  // A text past 1 MiB, and one that does not parse, named by the source.
  st = ValidateSceneInput(std::string(kMaxSceneTextBytes + 1, ' '), "spec.scene.scene_json", {})
           .status();
  EXPECT_NE(Message(st).find("scene_json is 1048577 bytes; at most"), std::string::npos)
      << Message(st);
  st = ValidateSceneInput("{\"stages\": 3}", "spec.scene.scene_json", {}).status();
  EXPECT_EQ(Message(st).rfind("spec.scene.scene_json: ", 0), 0u) << Message(st);
}

// A grid's .prj or a shapefile's sidecars may come along without the scene naming them.
TEST(SceneInputTest, SidecarsOfNamedFilesMayBeAttached) {
  EXPECT_EQ(SidecarFiles("dem/valley.asc"), std::vector<std::string>{"dem/valley.prj"});
  EXPECT_EQ(SidecarFiles("a.SHP").size(), 4u);
  EXPECT_TRUE(SidecarFiles("a.tif").empty());
  EXPECT_TRUE(SidecarFiles("dir.v/file").empty());
  std::string text = kScene;
  text.replace(text.find("meshes/chute.stl"), std::strlen("meshes/chute.stl"), "valley.asc");
  text.replace(text.find("\"type\": \"mesh\""), std::strlen("\"type\": \"mesh\""),
               "\"type\": \"terrain\"");
  text.replace(text.find("\"stl\""), 5, "\"file\"");
  Result<Scene> s = ValidateSceneInput(
      text, "scene", {{"valley.asc", 10}, {"valley.prj", 5}, {"packing.csv", 50}});
  EXPECT_TRUE(s.ok()) << s.status().message();
  const Status st = ValidateSceneInput(text, "scene",
                                       {{"valley.asc", 10}, {"other.prj", 5}, {"packing.csv", 50}})
                        .status();
  EXPECT_NE(Message(st).find("\"other.prj\" is not named"), std::string::npos) << Message(st);
}

TEST(SceneInputTest, AttachedPathsStayInsideTheirFolder) {
  for (const char* good : {"a.stl", "meshes/a-1_b.STL", "x/y/z.csv", ".hidden"})
    EXPECT_TRUE(CheckAttachmentPath(good, "f").ok()) << good;
  const struct {
    const char* path;
    const char* why;
  } bad[] = {
      {"", "is empty"},
      {"/etc/passwd", "is absolute"},
      {"../up.stl", "leaves the scene's folder"},
      {"a/../../b", "leaves the scene's folder"},
      {"a//b", "empty or \".\" part"},
      {"./a", "empty or \".\" part"},
      {"a/", "empty or \".\" part"},
      {"a\\b", "a character other than"},
      {"a b", "a character other than"},
      {"caf\xc3\xa9", "a character other than"},
  };
  for (const auto& b : bad) {
    const Status st = CheckAttachmentPath(b.path, "files[0].path");
    EXPECT_NE(Message(st).find(b.why), std::string::npos) << b.path << ": " << Message(st);
    EXPECT_EQ(Message(st).rfind("files[0].path", 0), 0u) << Message(st);
  }
  EXPECT_FALSE(CheckAttachmentPath(std::string(201, 'a'), "f").ok());
  EXPECT_FALSE(CheckAttachmentPath(std::string("a\0b", 3), "f").ok());
  // The scene's own reference is checked too (demd would otherwise refuse the attachment).
  std::string up = kScene;
  up.replace(up.find("meshes/chute.stl"), std::strlen("meshes/chute.stl"), "../chute.stl");
  const Status st = ValidateSceneInput(up, "scene", {{"../chute.stl", 1}, {"packing.csv", 1}})
                        .status();
  EXPECT_NE(Message(st).find("files[0].path = \"../chute.stl\" leaves"), std::string::npos)
      << Message(st);
}

TEST(JsonPatchTest, SetsKeysAndIndicesAndAddsALastKey) {
  Result<Json> root = ParseJson(kScene, "scene");
  ASSERT_TRUE(root.ok());
  ASSERT_TRUE(SetJsonPath(&*root, "insertion[0].seed", Json::Number(9, 0, 0)).ok());
  ASSERT_TRUE(SetJsonPath(&*root, "walls[0].point[2]", Json::Number(-0.5, 0, 0)).ok());
  ASSERT_TRUE(SetJsonPath(&*root, "default_interaction", Json::Object({}, 0, 0)).ok());
  ASSERT_TRUE(SetJsonPath(&*root, "default_interaction.sliding_friction",
                          Json::Number(0.3, 0, 0)).ok());
  const Json& j = *root;
  EXPECT_EQ(j.Find("insertion")->items()[0].Find("seed")->number(), 9);
  EXPECT_EQ(j.Find("walls")->items()[0].Find("point")->items()[2].number(), -0.5);
  EXPECT_EQ(j.Find("default_interaction")->Find("sliding_friction")->number(), 0.3);
  EXPECT_EQ(j.members().back().first, "default_interaction");  // added at the end
  // Missing objects on the way are added too (a misspelt key then meets the scene parser).
  Json copy = *root;
  ASSERT_TRUE(SetJsonPath(&copy, "a.b.c", Json::Number(2, 0, 0)).ok());
  EXPECT_EQ(copy.Find("a")->Find("b")->Find("c")->number(), 2);
}

TEST(JsonPatchTest, ABadPathSaysWhichStepDoesNotFit) {
  Result<Json> root = ParseJson(kScene, "scene");
  ASSERT_TRUE(root.ok());
  const struct {
    const char* path;
    const char* why;
  } bad[] = {
      {"", "is empty"},
      {"[0]", "must start with a key"},
      {"insertion[5].seed", "insertion has 2 items; no [5]"},
      {"stages.run.time.x", "stages.run.time is number, not an object"},
      {"stages[0]", "stages is object, not an array"},
      {"insertion[0]seed", "expected '.' or '['"},
      {"insertion[x]", "expected an index [N]"},
      {"a..b", "expected a key"},
      {"a.b c", "expected '.' or '['"},
      {"insertion[1234567890]", "expected an index [N]"},
  };
  for (const auto& b : bad) {
    Json copy = *root;
    const Status st = SetJsonPath(&copy, b.path, Json::Number(1, 0, 0));
    EXPECT_NE(Message(st).find(b.why), std::string::npos) << b.path << ": " << Message(st);
  }
}

// WriteJson's text parses back to the same tree, numbers to the last bit.
TEST(JsonPatchTest, WrittenTextReadsBackBitForBit) {
  const double values[] = {0.1, 1.0 / 3.0, 1e-300, 5e-324, -0.0, 9007199254740993.0,
                           std::numeric_limits<double>::max(), 2.5e-5, 123456789.125};
  std::vector<Json> items;
  for (double v : values) items.push_back(Json::Number(v, 0, 0));
  std::vector<Json::Member> members;
  members.emplace_back("numbers", Json::Array(items, 0, 0));
  members.emplace_back("text", Json::String("a \"quoted\" \\ line\nand \xc3\xa9", 0, 0));
  members.emplace_back("flags", Json::Array({Json::Bool(true, 0, 0), Json::Null(0, 0)}, 0, 0));
  members.emplace_back("nested", Json::Array({Json::Object({}, 0, 0), Json::Array({}, 0, 0)}, 0, 0));
  const Json tree = Json::Object(members, 0, 0);
  const std::string text = WriteJson(tree);
  Result<Json> back = ParseJson(text, "written");
  ASSERT_TRUE(back.ok()) << back.status().message() << "\n" << text;
  const std::vector<Json>& got = back->Find("numbers")->items();
  ASSERT_EQ(got.size(), std::size(values));
  for (size_t k = 0; k < got.size(); ++k) {
    const double a = got[k].number(), b = values[k];
    EXPECT_EQ(std::memcmp(&a, &b, sizeof a), 0) << k << ": " << a << " vs " << b;
  }
  EXPECT_EQ(back->Find("text")->string(), tree.Find("text")->string());
  EXPECT_TRUE(back->Find("flags")->items()[0].boolean());
  EXPECT_TRUE(back->Find("flags")->items()[1].is_null());
  EXPECT_EQ(WriteJson(*back), text);
}

TEST(SceneSweepTest, EveryCombinationInOrderWithItsReplicateIndex) {
  const std::vector<VaryField> vary = {
      {"default_interaction.sliding_friction", {"0.2", "0.5", "0.8"}, false},
      {"insertion[0].seed", {"1", "2"}, true},
  };
  Result<std::vector<SceneVariant>> v = ExpandSceneSweep(kScene, "scene", vary, kFiles);
  ASSERT_TRUE(v.ok()) << v.status().message();
  ASSERT_EQ(v->size(), 6u);
  const double mu[] = {0.2, 0.2, 0.5, 0.5, 0.8, 0.8};
  for (size_t k = 0; k < v->size(); ++k) {
    const SceneVariant& c = (*v)[k];
    EXPECT_EQ(c.replicate, static_cast<int>(k % 2)) << k;
    ASSERT_EQ(c.values.size(), 2u);
    EXPECT_EQ(c.values[1].second, k % 2 ? "2" : "1");
    // The case's scene parses with its values in place.
    Result<Scene> s = ValidateSceneInput(c.text, "case", kFiles);
    ASSERT_TRUE(s.ok()) << s.status().message();
    EXPECT_EQ(s->default_interaction.sliding_friction, mu[k]) << k;
    EXPECT_EQ(s->insertion[0].seed, k % 2 ? 2u : 1u) << k;
  }
}

TEST(SceneSweepTest, BadEntriesAreNamedAndBadCombinationsSaySo) {
  auto error = [](const std::vector<VaryField>& vary) {
    Result<std::vector<SceneVariant>> v = ExpandSceneSweep(kScene, "scene", vary, kFiles);
    return v.ok() ? std::string("(ok)") : v.status().message();
  };
  EXPECT_NE(error({}).find("vary is empty"), std::string::npos);
  EXPECT_NE(error({{"stages.run.time", {}, false}}).find("vary[0].values has 0 values"),
            std::string::npos);
  EXPECT_NE(error({{"stages.run.time", {"0.1"}, false}, {"stages.run.time", {"0.2"}, false}})
                .find("vary[1].field = \"stages.run.time\" is varied twice"),
            std::string::npos);
  EXPECT_NE(error({{"stages.run.time", {"0.1", "NaN"}, false}}).find("vary[0].values[1]"),
            std::string::npos);
  EXPECT_NE(error({{"walls[7].stl", {"\"x.stl\""}, false}}).find("vary[0].field: field path"),
            std::string::npos);
  EXPECT_NE(error({{"defualt_interaction.sliding_friction", {"0.3"}, false}})
                .find("unknown key \"defualt_interaction\""),
            std::string::npos)
      << error({{"defualt_interaction.sliding_friction", {"0.3"}, false}});
  // A value the scene's own rules refuse: the combination, and no line (it would be the
  // rewritten text's).
  const std::string m = error({{"insertion[0].count", {"5", "-1"}, false}});
  EXPECT_NE(m.find("with insertion[0].count = -1: scene: insertion[0].count"), std::string::npos)
      << m;
  EXPECT_EQ(m.find("(line"), std::string::npos) << m;
  // A value naming a file that is not attached.
  EXPECT_NE(error({{"walls[1].stl", {"\"other.stl\""}, false}}).find("which is not attached"),
            std::string::npos);
  // At most 10,000 combinations.
  std::vector<std::string> many(101, "1");
  for (size_t k = 0; k < many.size(); ++k) many[k] = std::to_string(k + 1);
  EXPECT_NE(error({{"insertion[0].seed", many, false}, {"insertion[0].count", many, false}})
                .find("10201 combinations; at most 10000"),
            std::string::npos);
}

}  // namespace
}  // namespace dem::scene
