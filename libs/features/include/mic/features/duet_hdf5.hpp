// DUET's feature files, read as published (cshizhe/VLN-DUET's
// datasets/REVERIE/features):
//  - view features, e.g. pth_vit_base_patch16_224_imagenet.hdf5: one dataset
//    per "{scan}_{viewpoint}" key, shape (36, D), float; the first
//    `image_feat_size` columns are the image feature (D may be larger);
//  - object features, e.g. obj.avg.top3.min80_vit_base_patch16_224_imagenet.hdf5:
//    one dataset per key, shape (n, D), with attributes `obj_ids` (n
//    integers, or strings of them), `bboxes` (n x 4), `directions` (n x 2:
//    heading, elevation) and `sizes` (n x 2).
// Datasets are read on first use and kept in a bounded cache (least recently
// used out). A missing key, a wrong shape or a missing attribute is an
// InputError naming the file and the key. Thread-safe (the serial HDF5
// library is not: every HDF5 call here is made under one lock).
#pragma once

#include <array>
#include <cstddef>
#include <filesystem>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace mic::features {

// A row-major float matrix.
struct Matrix {
  int rows = 0, cols = 0;
  std::vector<float> values;
  const float* row(int r) const { return values.data() + static_cast<std::size_t>(r) * cols; }
};

struct ObjectFeatures {
  Matrix features;                               // n x D
  std::vector<int> obj_ids;                      // REVERIE's object ids
  std::vector<std::array<float, 4>> bboxes;      // as DUET wrote them
  std::vector<std::array<float, 2>> directions;  // heading, elevation (radians)
  std::vector<std::array<float, 2>> sizes;
};

std::string feature_key(const std::string& scan, const std::string& viewpoint);  // "{scan}_{viewpoint}"

class Hdf5File;  // an open file (duet_hdf5.cpp)

class ViewFeatureStore {
 public:
  // Opens `file` (its keys are listed now; no dataset is read).
  // `image_feat_size` 0 takes every column.
  ViewFeatureStore(const std::filesystem::path& file, int image_feat_size, std::size_t cache_entries = 4096);
  ~ViewFeatureStore();
  // 36 x image_feat_size.
  std::shared_ptr<const Matrix> get(const std::string& scan, const std::string& viewpoint) const;
  bool contains(const std::string& scan, const std::string& viewpoint) const;
  const std::vector<std::string>& keys() const;  // sorted
  // The stored shape of a key's dataset (rows, columns), read without its data.
  std::pair<long long, long long> shape(const std::string& key) const;
  int image_feat_size() const { return image_feat_size_; }

 private:
  std::unique_ptr<Hdf5File> file_;
  int image_feat_size_;
};

class ObjectFeatureStore {
 public:
  ObjectFeatureStore(const std::filesystem::path& file, std::size_t cache_entries = 4096);
  ~ObjectFeatureStore();
  std::shared_ptr<const ObjectFeatures> get(const std::string& scan, const std::string& viewpoint) const;
  bool contains(const std::string& scan, const std::string& viewpoint) const;
  const std::vector<std::string>& keys() const;  // sorted
  std::pair<long long, long long> shape(const std::string& key) const;

 private:
  std::unique_ptr<Hdf5File> file_;
};

}  // namespace mic::features
