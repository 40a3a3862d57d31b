#include "datasets/objects/object_set.h"

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <cstdio>
#include <filesystem>

#include "datasets/bop_dataset.h"
#include "datasets/json_util.h"
#include "src/core/error.h"
#include "src/core/file_io.h"
#include "src/core/ply.h"

namespace dlppf {
namespace {

namespace fs = std::filesystem;

std::string Lower(std::string s) {
  for (char& ch : s) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return s;
}

// LM-O's eight objects: BOP's obj_id, LineMOD's name, and the paper's object where it is one of the nine.
struct LmoName {
  int obj_id;
  const char* name;
  const char* display_name;
  int paper_id;  // Table 1's object, or 0
};
constexpr LmoName kLmoNames[] = {
    {1, "ape", "Ape", 0},         {5, "can", "Can", 0},          {6, "cat", "Cat", 0},
    {8, "driller", "Driller", 2}, {9, "duck", "Duck", 3},        {10, "eggbox", "Eggbox", 0},
    {11, "glue", "Glue", 5},      {12, "holepuncher", "Holepuncher", 6},
};

std::string SymmetryNote(const ModelInfo& info) {
  if (info.symmetries_discrete.empty() && info.symmetries_continuous.empty()) return "none";
  return "discrete: " + std::to_string(info.symmetries_discrete.size()) + ", continuous: " +
         std::to_string(info.symmetries_continuous.size()) + " (BOP's models_info.json)";
}

}  // namespace

std::string ObjectSet::LmoDir() {
  const char* env = std::getenv("DLPPF_LMO_DIR");
  if (env && *env) return env;
  return DLPPF_DEFAULT_LMO_DIR;
}

std::unique_ptr<ObjectSet> ObjectSet::MakeLmo(const std::string& dir) {
  if (!FileExists(BopPaths(dir).ModelsInfo()))
    ThrowError(BopPaths(dir).ModelsInfo(), "object_set",
               "the lmo set needs LM-O's models (set DLPPF_LMO_DIR to a folder with models/ and models_eval/)");
  std::vector<FolderObject> objects;
  for (const LmoName& n : kLmoNames) objects.push_back({n.obj_id, n.name, n.display_name});
  return MakeFromFolder(dir, kLmoObjectSet, objects);
}

std::unique_ptr<ObjectSet> ObjectSet::MakeFromFolder(const std::string& dir, const std::string& name,
                                                     std::vector<FolderObject> objects) {
  std::unique_ptr<ObjectSet> set(new ObjectSet());
  set->name_ = name;
  set->procedural_ = false;
  set->dir_ = dir;
  const BopPaths paths(dir);
  if (!FileExists(paths.ModelsInfo())) ThrowError(paths.ModelsInfo(), "object_set", "missing: a models folder needs models/models_info.json");
  set->info_ = ReadModelsInfo(paths.ModelsInfo());
  set->info_eval_ = FileExists(paths.ModelsInfo("eval")) ? ReadModelsInfo(paths.ModelsInfo("eval")) : set->info_;
  if (objects.empty()) {
    // Names from objects.json (dlppf objects import), else BOP's obj_NNNNNN.
    std::map<int, std::string> names;
    const std::string list = (fs::path(dir) / "objects.json").string();
    if (FileExists(list)) {
      const json_util::Json j = json_util::ParseFile(list);
      if (!j.is_object() || !j.contains("objects") || !j["objects"].is_array()) ThrowError(list, "objects", "expected a list");
      for (const json_util::Json& o : j["objects"]) {
        if (!o.is_object() || !o.contains("obj_id") || !o["obj_id"].is_number_integer() || !o.contains("name") || !o["name"].is_string())
          ThrowError(list, "objects", "each entry needs an integer obj_id and a name");
        names[o["obj_id"].get<int>()] = o["name"].get<std::string>();
      }
    }
    for (const auto& [id, info] : set->info_) {
      char fallback[32];
      std::snprintf(fallback, sizeof(fallback), "obj_%06d", id);
      const std::string n = names.count(id) ? names[id] : fallback;
      objects.push_back({id, Lower(n), n});
    }
  }
  for (const FolderObject& n : objects) {
    auto it = set->info_.find(n.obj_id);
    if (it == set->info_.end()) ThrowError(paths.ModelsInfo(), std::to_string(n.obj_id), "object missing");
    if (!set->info_eval_.count(n.obj_id)) ThrowError(paths.ModelsInfo("eval"), std::to_string(n.obj_id), "object missing");
    CatalogueEntry e;
    e.obj_id = n.obj_id;
    e.name = n.name;
    e.display_name = n.display_name;
    e.size_mm = it->second.size;
    e.symmetry_note = SymmetryNote(it->second);
    e.symmetries_discrete = it->second.symmetries_discrete;
    e.symmetries_continuous = it->second.symmetries_continuous;
    // The model is read once, here: the scan as published (normals from its faces where it has none).
    auto model = std::make_unique<ObjectModel>();
    model->mesh = ReadPly(paths.ModelPly(n.obj_id));
    if (!model->mesh.HasNormals()) ComputeVertexNormals(&model->mesh);
    model->info = it->second;
    // The dominant colour: the mean vertex colour of the scan.
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto& c : model->mesh.colors) mean += Eigen::Vector3d(c[0], c[1], c[2]);
    if (!model->mesh.colors.empty()) mean /= static_cast<double>(model->mesh.colors.size());
    for (int k = 0; k < 3; ++k) e.color[k] = static_cast<uint8_t>(std::lround(std::clamp(mean[k], 0.0, 255.0)));
    model->entry = e;
    set->models_.emplace(std::make_pair(n.obj_id, 0.0), std::move(model));
    set->entries_.push_back(std::move(e));
  }
  return set;
}

const ObjectSet& ObjectSet::Get(const std::string& name) {
  static std::mutex mutex;
  static std::map<std::string, std::unique_ptr<ObjectSet>> sets;
  const std::string key = Lower(name);
  std::lock_guard<std::mutex> lock(mutex);
  auto it = sets.find(key);
  if (it != sets.end()) return *it->second;
  std::unique_ptr<ObjectSet> set;
  if (key == kPaperObjectSet) {
    set.reset(new ObjectSet());
    set->name_ = kPaperObjectSet;
    set->entries_ = Catalogue();
  } else if (key == kLmoObjectSet) {
    set = MakeLmo(LmoDir());
  } else if (DirectoryExists(name)) {
    set = MakeFromFolder(name, name, {});
  } else {
    ThrowError("", "object_set", "unknown object set '" + name + "', expected paper, lmo or a models folder (models/models_info.json)");
  }
  return *sets.emplace(key, std::move(set)).first->second;
}

int ObjectSet::PaperCounterpart(int obj_id) const {
  if (procedural_) return obj_id >= 1 && obj_id <= 9 ? obj_id : 0;
  if (name_ != kLmoObjectSet) return 0;
  for (const LmoName& n : kLmoNames)
    if (n.obj_id == obj_id) return n.paper_id;
  return 0;
}

std::vector<int> ObjectSet::Ids() const {
  std::vector<int> ids;
  for (const CatalogueEntry& e : entries_) ids.push_back(e.obj_id);
  return ids;
}

const CatalogueEntry& ObjectSet::Lookup(int obj_id) const {
  if (procedural_) return CatalogueLookup(obj_id);
  for (const CatalogueEntry& e : entries_)
    if (e.obj_id == obj_id) return e;
  std::string ids;
  for (const CatalogueEntry& e : entries_) ids += (ids.empty() ? "" : ", ") + std::to_string(e.obj_id);
  ThrowError("", "obj_id", "no object " + std::to_string(obj_id) + " in the " + name_ + " set, expected one of " + ids);
}

const CatalogueEntry& ObjectSet::Lookup(const std::string& name_or_id) const {
  if (procedural_) return CatalogueLookup(name_or_id);
  std::string names;
  for (const CatalogueEntry& e : entries_) {
    if (e.name == Lower(name_or_id) || std::to_string(e.obj_id) == name_or_id) return e;
    names += (names.empty() ? "" : ", ") + e.name;
  }
  ThrowError("", "object", "unknown object '" + name_or_id + "' in the " + name_ + " set, expected one of " + names);
}

const ObjectModel& ObjectSet::Model(int obj_id, double cell_size_mm) const {
  const CatalogueEntry& entry = Lookup(obj_id);  // throws before anything is built
  const std::pair<int, double> key(obj_id, procedural_ ? cell_size_mm : 0.0);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = models_.find(key);
    if (it != models_.end()) return *it->second;
  }
  // Only the procedural set gets here (the scans are read when the set is made).
  auto model = std::make_unique<ObjectModel>(BuildCatalogueObject(entry.obj_id, cell_size_mm));
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = models_.emplace(key, std::move(model)).first;  // a racing builder's copy is dropped
  return *it->second;
}

void ObjectSet::Export(const std::string& dir, const CatalogueOptions& options, const std::vector<int>& ids_in) const {
  if (procedural_) {
    ExportCatalogue(dir, options, ids_in);
    return;
  }
  const std::string problem = options.Check();
  if (!problem.empty()) ThrowError("", "CatalogueOptions", problem);
  const std::vector<int> ids = ids_in.empty() ? Ids() : ids_in;
  for (int id : ids) Lookup(id);  // all valid before anything is written
  const BopPaths from(dir_), to(dir);
  ModelsInfo info, info_eval;
  for (int id : ids) {
    for (const char* type : {"", "eval"}) {
      const std::string target = to.ModelPly(id, type);
      MakeDirectories(fs::path(target).parent_path().string());
      WriteFileAtomic(target, ReadFileToString(from.ModelPly(id, type)));
    }
    info[id] = info_.at(id);
    info_eval[id] = info_eval_.at(id);
  }
  WriteModelsInfo(to.ModelsInfo(), info);
  WriteModelsInfo(to.ModelsInfo("eval"), info_eval);
  std::vector<std::pair<int, std::string>> names;
  for (int id : ids) names.emplace_back(id, Lookup(id).display_name);
  WriteObjectNames(dir, names);
}

std::map<int, std::string> DatasetObjectNames(const std::string& dataset_dir, const std::string& names_file) {
  using json_util::Json;
  std::map<int, std::string> names;
  const std::string rig = (fs::path(dataset_dir) / "rig.json").string();
  if (FileExists(rig)) {
    const Json j = json_util::ParseFile(rig);
    if (j.is_object() && j.value("format", "") == "dlppf-rig-1") {
      std::string set = kPaperObjectSet;
      if (j.contains("protocol") && j["protocol"].is_object() && j["protocol"].contains("object_set")) {
        const Json& v = j["protocol"]["object_set"];
        if (!v.is_string()) ThrowError(rig, "protocol.object_set", "expected a string");
        set = v.get<std::string>();
      }
      for (const CatalogueEntry& e : ObjectSet::Get(set).Entries()) names[e.obj_id] = e.display_name;
    }
  }
  // A dataset of one's own objects (from-recording copies `dlppf objects import`'s objects.json).
  const std::string own = (fs::path(dataset_dir) / "objects.json").string();
  if (FileExists(own)) {
    const Json j = json_util::ParseFile(own);
    if (!j.is_object() || j.value("format", "") != "dlppf-objects-1" || !j.contains("objects") || !j["objects"].is_array())
      ThrowError(own, "format", "expected dlppf-objects-1 with a list of objects");
    for (const Json& o : j["objects"]) {
      if (!o.is_object() || !o.contains("obj_id") || !o["obj_id"].is_number_integer() || !o.contains("name") || !o["name"].is_string())
        ThrowError(own, "objects", "each entry needs an integer obj_id and a name");
      names[o["obj_id"].get<int>()] = o["name"].get<std::string>();
    }
  }
  if (!names_file.empty()) {
    const Json j = json_util::ParseFile(names_file);
    if (!j.is_object()) ThrowError(names_file, "", "expected an object {\"obj_id\": \"name\", ...}");
    for (const auto& [key, value] : j.items()) {
      const int id = json_util::IdKey(key, names_file);
      if (!value.is_string() || value.get<std::string>().empty())
        ThrowError(names_file, "[\"" + key + "\"]", "expected a non-empty string");
      names[id] = value.get<std::string>();
    }
  }
  return names;
}

}  // namespace dlppf
