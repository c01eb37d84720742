// Hugging Face safetensors files: read by mmap (tensors are views into the
// mapping, nothing is copied until asked), and written, for tests and
// benchmarks that make small checkpoints.
//
// Format: 8-byte little-endian header length N, N bytes of JSON
// {name: {"dtype", "shape", "data_offsets": [begin, end]}, "__metadata__": {str: str}},
// then the data (offsets relative to the end of the header).
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace mic_support {

struct SafeTensor {
  std::string name;
  std::string dtype;  // "F32", "F16", "BF16", "F64", "I64", "I32", "I16", "I8", "U8", "BOOL"
  std::vector<std::int64_t> shape;
  const unsigned char* data = nullptr;  // into the mapping
  std::size_t nbytes = 0;

  std::int64_t numel() const;
};

// Bytes per element of a safetensors dtype; 0 for an unknown one.
std::size_t safetensors_dtype_size(const std::string& dtype);

class SafetensorsFile {
 public:
  // Maps `path` and checks the header: valid JSON, known dtypes, offsets
  // inside the file and consistent with the shapes. Errors name the file
  // (and the tensor).
  explicit SafetensorsFile(const std::string& path);
  ~SafetensorsFile();
  SafetensorsFile(const SafetensorsFile&) = delete;
  SafetensorsFile& operator=(const SafetensorsFile&) = delete;

  const std::string& path() const { return path_; }
  bool contains(const std::string& name) const { return tensors_.count(name) != 0; }
  // Throws std::runtime_error naming the file and the tensor when absent.
  const SafeTensor& tensor(const std::string& name) const;
  std::vector<std::string> names() const;
  const std::map<std::string, std::string>& metadata() const { return metadata_; }

  // The tensor's values as float32 (F32 copied; F16, BF16, F64 converted).
  std::vector<float> to_float32(const SafeTensor& t) const;

 private:
  std::string path_;
  void* map_ = nullptr;
  std::size_t map_size_ = 0;
  std::map<std::string, SafeTensor> tensors_;
  std::map<std::string, std::string> metadata_;
};

// One float32 tensor to write.
struct SafeTensorF32 {
  std::string name;
  std::vector<std::int64_t> shape;
  std::vector<float> values;
};

// Writes float32 tensors (as "F32", or "F16" / "BF16" when `dtype` says so)
// atomically (a temporary file, then rename).
void write_safetensors(const std::string& path, const std::vector<SafeTensorF32>& tensors,
                       const std::map<std::string, std::string>& metadata = {}, const std::string& dtype = "F32");

// One tensor of any safetensors dtype, as its raw little-endian bytes.
struct SafeTensorBytes {
  std::string name;
  std::string dtype;  // as SafeTensor::dtype
  std::vector<std::int64_t> shape;
  std::vector<unsigned char> bytes;
};

// Writes tensors of any dtype (int64 ids, bool masks, ...) atomically; the
// byte count of each must match its shape and dtype.
void write_safetensors_bytes(const std::string& path, const std::vector<SafeTensorBytes>& tensors,
                             const std::map<std::string, std::string>& metadata = {});

// float <-> half / bfloat16 bit conversions (round to nearest even).
float half_to_float(std::uint16_t h);
std::uint16_t float_to_half(float f);
float bfloat16_to_float(std::uint16_t b);
std::uint16_t float_to_bfloat16(float f);

}  // namespace mic_support
