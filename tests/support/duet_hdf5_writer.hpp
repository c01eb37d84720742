// Writes small HDF5 files in exactly the layout of DUET's feature files (as
// h5py writes them: one float32 dataset per "{scan}_{viewpoint}" key at the
// root; object files add the attributes obj_ids, bboxes, directions, sizes),
// for the tests of mic::features and of the commands that read them.
#pragma once

#include <hdf5.h>

#include <filesystem>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace mic::testing {

struct DuetObjects {
  std::vector<std::vector<float>> features;  // n rows of D
  std::vector<long long> obj_ids;            // written as int64, as numpy writes them
  std::vector<std::string> obj_id_strings;   // if given, written as strings instead
  std::vector<std::vector<float>> bboxes, directions, sizes;
};

namespace detail {
inline hid_t check(hid_t id, const char* what) {
  if (id < 0) throw std::runtime_error(std::string("HDF5 writer: ") + what);
  return id;
}
inline void float_dataset(hid_t file, const std::string& key, const std::vector<std::vector<float>>& rows, hsize_t cols) {
  std::vector<float> flat;
  for (const auto& r : rows) flat.insert(flat.end(), r.begin(), r.end());
  hsize_t dims[2] = {rows.size(), cols};
  hid_t space = check(H5Screate_simple(2, dims, nullptr), "dataspace");
  hid_t set = check(H5Dcreate2(file, key.c_str(), H5T_IEEE_F32LE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), key.c_str());
  if (!flat.empty()) H5Dwrite(set, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, flat.data());
  H5Dclose(set);
  H5Sclose(space);
}
inline void float_attribute(hid_t set, const char* name, const std::vector<std::vector<float>>& rows, hsize_t cols) {
  std::vector<float> flat;
  for (const auto& r : rows) flat.insert(flat.end(), r.begin(), r.end());
  hsize_t dims[2] = {rows.size(), cols};
  hid_t space = check(H5Screate_simple(2, dims, nullptr), "dataspace");
  hid_t attr = check(H5Acreate2(set, name, H5T_IEEE_F32LE, space, H5P_DEFAULT, H5P_DEFAULT), name);
  H5Awrite(attr, H5T_NATIVE_FLOAT, flat.data());
  H5Aclose(attr);
  H5Sclose(space);
}
inline void id_attribute(hid_t set, const DuetObjects& o) {
  const hsize_t n = o.obj_id_strings.empty() ? o.obj_ids.size() : o.obj_id_strings.size();
  hid_t space = check(H5Screate_simple(1, &n, nullptr), "dataspace");
  if (o.obj_id_strings.empty()) {
    hid_t attr = check(H5Acreate2(set, "obj_ids", H5T_STD_I64LE, space, H5P_DEFAULT, H5P_DEFAULT), "obj_ids");
    H5Awrite(attr, H5T_NATIVE_LLONG, o.obj_ids.data());
    H5Aclose(attr);
  } else {  // variable-length strings, as h5py writes a list of str
    hid_t type = H5Tcopy(H5T_C_S1);
    H5Tset_size(type, H5T_VARIABLE);
    std::vector<const char*> raw;
    for (const auto& s : o.obj_id_strings) raw.push_back(s.c_str());
    hid_t attr = check(H5Acreate2(set, "obj_ids", type, space, H5P_DEFAULT, H5P_DEFAULT), "obj_ids");
    H5Awrite(attr, type, raw.data());
    H5Aclose(attr);
    H5Tclose(type);
  }
  H5Sclose(space);
}
}  // namespace detail

// View features: key -> 36 rows of D floats.
inline void write_duet_view_features(const std::filesystem::path& file,
                                     const std::map<std::string, std::vector<std::vector<float>>>& views) {
  hid_t f = detail::check(H5Fcreate(file.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), file.c_str());
  for (const auto& [key, rows] : views) detail::float_dataset(f, key, rows, rows.empty() ? 0 : rows[0].size());
  H5Fclose(f);
}

// Object features: key -> objects with their attributes.
inline void write_duet_object_features(const std::filesystem::path& file, const std::map<std::string, DuetObjects>& objects,
                                       const std::vector<std::string>& omit_attribute = {}) {
  hid_t f = detail::check(H5Fcreate(file.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), file.c_str());
  auto omitted = [&](const char* name) {
    for (const auto& o : omit_attribute)
      if (o == name) return true;
    return false;
  };
  for (const auto& [key, o] : objects) {
    detail::float_dataset(f, key, o.features, o.features.empty() ? 768 : o.features[0].size());
    hid_t set = H5Dopen2(f, key.c_str(), H5P_DEFAULT);
    if (!omitted("obj_ids")) detail::id_attribute(set, o);
    if (!omitted("bboxes")) detail::float_attribute(set, "bboxes", o.bboxes, 4);
    if (!omitted("directions")) detail::float_attribute(set, "directions", o.directions, 2);
    if (!omitted("sizes")) detail::float_attribute(set, "sizes", o.sizes, 2);
    H5Dclose(set);
  }
  H5Fclose(f);
}

}  // namespace mic::testing
