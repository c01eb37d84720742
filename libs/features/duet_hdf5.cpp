#include "mic/features/duet_hdf5.hpp"

#include <hdf5.h>

#include <algorithm>
#include <cstdint>
#include <list>
#include <mutex>
#include <unordered_map>

#include "mic/base/io.hpp"

namespace mic::features {

using base::InputError;

std::string feature_key(const std::string& scan, const std::string& viewpoint) { return scan + "_" + viewpoint; }

namespace {

std::mutex& hdf5_lock() {  // the serial HDF5 library is not thread-safe
  static std::mutex m;
  return m;
}

// Closes an HDF5 handle when it leaves scope.
struct Handle {
  hid_t id;
  herr_t (*close)(hid_t);
  ~Handle() {
    if (id >= 0) close(id);
  }
};

// (The HDF5 1.10 API, Debian 12's.)
herr_t collect_dataset(hid_t group, const char* name, const H5L_info_t*, void* out) {
  H5O_info_t info;
  if (H5Oget_info_by_name2(group, name, &info, H5O_INFO_BASIC, H5P_DEFAULT) >= 0 && info.type == H5O_TYPE_DATASET)
    static_cast<std::vector<std::string>*>(out)->push_back(name);
  return 0;
}

// The dimensions of a dataspace.
std::vector<hsize_t> dims_of(hid_t space) {
  const int rank = H5Sget_simple_extent_ndims(space);
  std::vector<hsize_t> dims(rank > 0 ? rank : 0);
  if (rank > 0) H5Sget_simple_extent_dims(space, dims.data(), nullptr);
  return dims;
}

std::string shape_text(const std::vector<hsize_t>& dims) {
  std::string s = "(";
  for (size_t i = 0; i < dims.size(); ++i) s += (i ? ", " : "") + std::to_string(dims[i]);
  return s + (dims.size() == 1 ? ",)" : ")");
}

}  // namespace

// One open file: its dataset names, typed reads and a bounded cache.
class Hdf5File {
 public:
  Hdf5File(const std::filesystem::path& path, std::size_t capacity) : path_(path.string()), capacity_(capacity) {
    std::lock_guard<std::mutex> lock(hdf5_lock());
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // errors are ours to report, not printed by the library
    if (!std::filesystem::exists(path)) throw InputError(path_, "", "no such file");
    if (H5Fis_hdf5(path_.c_str()) <= 0) throw InputError(path_, "", "not an HDF5 file");
    id_ = H5Fopen(path_.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    if (id_ < 0) throw InputError(path_, "", "cannot be opened as an HDF5 file");
    H5Literate(id_, H5_INDEX_NAME, H5_ITER_NATIVE, nullptr, collect_dataset, &keys_);
    std::sort(keys_.begin(), keys_.end());
  }
  ~Hdf5File() {
    std::lock_guard<std::mutex> lock(hdf5_lock());
    if (id_ >= 0) H5Fclose(id_);
  }
  const std::string& path() const { return path_; }
  const std::vector<std::string>& keys() const { return keys_; }
  bool contains(const std::string& key) const { return std::binary_search(keys_.begin(), keys_.end(), key); }

  // The cached value of `key`, or `read(key)` stored (the oldest dropped).
  template <class T, class Read>
  std::shared_ptr<const T> cached(const std::string& key, Read&& read) const {
    {
      std::lock_guard<std::mutex> lock(cache_mutex_);
      auto it = index_.find(key);
      if (it != index_.end()) {
        lru_.splice(lru_.begin(), lru_, it->second);
        return std::static_pointer_cast<const T>(it->second->second);
      }
    }
    if (!contains(key)) throw InputError(path_, key, "no such key (no features for this viewpoint)");
    auto value = std::make_shared<const T>(read(key));
    std::lock_guard<std::mutex> lock(cache_mutex_);
    if (!index_.count(key)) {
      lru_.emplace_front(key, value);
      index_[key] = lru_.begin();
      if (lru_.size() > capacity_) {
        index_.erase(lru_.back().first);
        lru_.pop_back();
      }
    }
    return value;
  }

  std::pair<long long, long long> shape(const std::string& key) const {
    if (!contains(key)) throw InputError(path_, key, "no such key");
    std::lock_guard<std::mutex> lock(hdf5_lock());
    Handle set{H5Dopen2(id_, key.c_str(), H5P_DEFAULT), H5Dclose};
    if (set.id < 0) throw InputError(path_, key, "cannot open the dataset");
    Handle space{H5Dget_space(set.id), H5Sclose};
    const auto dims = dims_of(space.id);
    if (dims.size() != 2) throw InputError(path_, key, "expected a 2-D dataset, got shape " + shape_text(dims));
    return {static_cast<long long>(dims[0]), static_cast<long long>(dims[1])};
  }

  // A 2-D float dataset.
  Matrix read_matrix(const std::string& key) const {
    std::lock_guard<std::mutex> lock(hdf5_lock());
    Handle set{H5Dopen2(id_, key.c_str(), H5P_DEFAULT), H5Dclose};
    if (set.id < 0) throw InputError(path_, key, "cannot open the dataset");
    Handle space{H5Dget_space(set.id), H5Sclose};
    const auto dims = dims_of(space.id);
    if (dims.size() != 2) throw InputError(path_, key, "expected a 2-D float dataset, got shape " + shape_text(dims));
    Matrix m;
    m.rows = static_cast<int>(dims[0]);
    m.cols = static_cast<int>(dims[1]);
    m.values.resize(dims[0] * dims[1]);
    if (!m.values.empty() && H5Dread(set.id, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, m.values.data()) < 0)
      throw InputError(path_, key, "cannot read the dataset as floats");
    return m;
  }

  // A numeric attribute of dataset `key` as floats, with its dimensions.
  std::vector<float> read_float_attribute(const std::string& key, const char* name, std::vector<hsize_t>& dims) const {
    std::lock_guard<std::mutex> lock(hdf5_lock());
    Handle attr = open_attribute(key, name);
    Handle space{H5Aget_space(attr.id), H5Sclose};
    dims = dims_of(space.id);
    hsize_t n = 1;
    for (hsize_t d : dims) n *= d;
    std::vector<float> values(n);
    if (n && H5Aread(attr.id, H5T_NATIVE_FLOAT, values.data()) < 0)
      throw InputError(path_, key + "/" + name, "expected numbers");
    return values;
  }

  // An attribute of integers, or of strings that are integers.
  std::vector<long long> read_integer_attribute(const std::string& key, const char* name) const {
    std::lock_guard<std::mutex> lock(hdf5_lock());
    Handle attr = open_attribute(key, name);
    Handle space{H5Aget_space(attr.id), H5Sclose};
    hsize_t n = 1;
    for (hsize_t d : dims_of(space.id)) n *= d;
    Handle type{H5Aget_type(attr.id), H5Tclose};
    std::vector<long long> out(n);
    if (H5Tget_class(type.id) == H5T_INTEGER) {
      if (n && H5Aread(attr.id, H5T_NATIVE_LLONG, out.data()) < 0) throw InputError(path_, key + "/" + name, "unreadable");
      return out;
    }
    if (H5Tget_class(type.id) != H5T_STRING) throw InputError(path_, key + "/" + name, "expected integers or strings of them");
    std::vector<std::string> texts = read_strings(attr.id, type.id, n, key + "/" + name);
    for (size_t i = 0; i < n; ++i) {
      try {
        size_t used = 0;
        out[i] = std::stoll(texts[i], &used);
        if (used != texts[i].size()) throw std::invalid_argument("");
      } catch (const std::exception&) {
        throw InputError(path_, key + "/" + name + "[" + std::to_string(i) + "]",
                         "expected an object id, got \"" + texts[i] + "\"");
      }
    }
    return out;
  }

 private:
  Handle open_attribute(const std::string& key, const char* name) const {
    Handle set{H5Dopen2(id_, key.c_str(), H5P_DEFAULT), H5Dclose};
    if (set.id < 0) throw InputError(path_, key, "cannot open the dataset");
    if (H5Aexists(set.id, name) <= 0) throw InputError(path_, key, std::string("no attribute '") + name + "'");
    return Handle{H5Aopen(set.id, name, H5P_DEFAULT), H5Aclose};
  }

  std::vector<std::string> read_strings(hid_t attr, hid_t type, hsize_t n, const std::string& where) const {
    std::vector<std::string> out(n);
    if (H5Tis_variable_str(type) > 0) {
      Handle mem{H5Tcopy(H5T_C_S1), H5Tclose};
      H5Tset_size(mem.id, H5T_VARIABLE);
      std::vector<char*> raw(n, nullptr);
      if (n && H5Aread(attr, mem.id, raw.data()) < 0) throw InputError(path_, where, "unreadable strings");
      for (size_t i = 0; i < n; ++i) out[i] = raw[i] ? raw[i] : "";
      Handle space{H5Screate_simple(1, &n, nullptr), H5Sclose};
      H5Dvlen_reclaim(mem.id, space.id, H5P_DEFAULT, raw.data());
      return out;
    }
    const size_t width = H5Tget_size(type);
    std::vector<char> raw(n * width);
    if (n && H5Aread(attr, type, raw.data()) < 0) throw InputError(path_, where, "unreadable strings");
    for (size_t i = 0; i < n; ++i) {
      std::string s(raw.data() + i * width, width);
      out[i] = s.substr(0, s.find('\0'));
    }
    return out;
  }

  std::string path_;
  hid_t id_ = -1;
  std::vector<std::string> keys_;
  std::size_t capacity_;
  using Entry = std::pair<std::string, std::shared_ptr<const void>>;
  mutable std::mutex cache_mutex_;
  mutable std::list<Entry> lru_;
  mutable std::unordered_map<std::string, std::list<Entry>::iterator> index_;
};

ViewFeatureStore::ViewFeatureStore(const std::filesystem::path& file, int image_feat_size, std::size_t cache_entries)
    : file_(std::make_unique<Hdf5File>(file, cache_entries)), image_feat_size_(image_feat_size) {
  if (image_feat_size < 0) throw InputError(file.string(), "image_feat_size", "expected a size >= 0");
}
ViewFeatureStore::~ViewFeatureStore() = default;

std::shared_ptr<const Matrix> ViewFeatureStore::get(const std::string& scan, const std::string& viewpoint) const {
  return file_->cached<Matrix>(feature_key(scan, viewpoint), [&](const std::string& key) {
    Matrix m = file_->read_matrix(key);
    const int want = image_feat_size_ > 0 ? image_feat_size_ : m.cols;
    if (m.rows != 36 || m.cols < want)
      throw InputError(file_->path(), key,
                       "expected 36 views of at least " + std::to_string(want) + " values (image_feat_size), got (" +
                           std::to_string(m.rows) + ", " + std::to_string(m.cols) + ") (viewpoint " + viewpoint + ")");
    if (want == m.cols) return m;
    Matrix cut;
    cut.rows = m.rows;
    cut.cols = want;
    cut.values.reserve(static_cast<size_t>(m.rows) * want);
    for (int r = 0; r < m.rows; ++r) cut.values.insert(cut.values.end(), m.row(r), m.row(r) + want);
    return cut;
  });
}
bool ViewFeatureStore::contains(const std::string& scan, const std::string& viewpoint) const {
  return file_->contains(feature_key(scan, viewpoint));
}
const std::vector<std::string>& ViewFeatureStore::keys() const { return file_->keys(); }
std::pair<long long, long long> ViewFeatureStore::shape(const std::string& key) const { return file_->shape(key); }

ObjectFeatureStore::ObjectFeatureStore(const std::filesystem::path& file, std::size_t cache_entries)
    : file_(std::make_unique<Hdf5File>(file, cache_entries)) {}
ObjectFeatureStore::~ObjectFeatureStore() = default;

namespace {
// Rows of `width` floats from an attribute of shape (n, width).
template <size_t width>
std::vector<std::array<float, width>> rows_of(const Hdf5File& f, const std::string& key, const char* name, int n) {
  std::vector<hsize_t> dims;
  const std::vector<float> v = f.read_float_attribute(key, name, dims);
  const bool empty_ok = n == 0 && v.empty();
  if (!empty_ok && (dims.size() != 2 || dims[0] != static_cast<hsize_t>(n) || dims[1] != width))
    throw InputError(f.path(), key + "/" + name,
                     "expected shape (" + std::to_string(n) + ", " + std::to_string(width) + "), got " + shape_text(dims));
  std::vector<std::array<float, width>> out(n);
  for (int i = 0; i < n; ++i) std::copy(v.begin() + i * width, v.begin() + (i + 1) * width, out[i].begin());
  return out;
}
}  // namespace

std::shared_ptr<const ObjectFeatures> ObjectFeatureStore::get(const std::string& scan, const std::string& viewpoint) const {
  return file_->cached<ObjectFeatures>(feature_key(scan, viewpoint), [&](const std::string& key) {
    ObjectFeatures o;
    o.features = file_->read_matrix(key);
    const int n = o.features.rows;
    const std::vector<long long> ids = file_->read_integer_attribute(key, "obj_ids");
    if (ids.size() != static_cast<size_t>(n))
      throw InputError(file_->path(), key + "/obj_ids",
                       "expected " + std::to_string(n) + " ids (one per feature row), got " + std::to_string(ids.size()));
    for (long long id : ids) {
      if (id < 0 || id > INT32_MAX)
        throw InputError(file_->path(), key + "/obj_ids", std::to_string(id) + " is not an object id (viewpoint " + viewpoint + ")");
      o.obj_ids.push_back(static_cast<int>(id));
    }
    o.bboxes = rows_of<4>(*file_, key, "bboxes", n);
    o.directions = rows_of<2>(*file_, key, "directions", n);
    o.sizes = rows_of<2>(*file_, key, "sizes", n);
    return o;
  });
}
bool ObjectFeatureStore::contains(const std::string& scan, const std::string& viewpoint) const {
  return file_->contains(feature_key(scan, viewpoint));
}
const std::vector<std::string>& ObjectFeatureStore::keys() const { return file_->keys(); }
std::pair<long long, long long> ObjectFeatureStore::shape(const std::string& key) const { return file_->shape(key); }

}  // namespace mic::features
