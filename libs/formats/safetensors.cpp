#include "mic/formats/safetensors.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

namespace mic_support {

std::int64_t SafeTensor::numel() const {
  std::int64_t n = 1;
  for (auto d : shape) n *= d;
  return n;
}

std::size_t safetensors_dtype_size(const std::string& d) {
  if (d == "F64" || d == "I64" || d == "U64") return 8;
  if (d == "F32" || d == "I32" || d == "U32") return 4;
  if (d == "F16" || d == "BF16" || d == "I16" || d == "U16") return 2;
  if (d == "I8" || d == "U8" || d == "BOOL") return 1;
  return 0;
}

SafetensorsFile::SafetensorsFile(const std::string& path) : path_(path) {
  auto fail = [&](const std::string& what) { return std::runtime_error(path + ": " + what); };
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw fail(std::string("cannot open safetensors file: ") + std::strerror(errno));
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    ::close(fd);
    throw fail("cannot stat");
  }
  map_size_ = static_cast<std::size_t>(st.st_size);
  if (map_size_ < 8) {
    ::close(fd);
    throw fail("not a safetensors file (shorter than its 8-byte header length)");
  }
  map_ = ::mmap(nullptr, map_size_, PROT_READ, MAP_PRIVATE, fd, 0);
  ::close(fd);
  if (map_ == MAP_FAILED) {
    map_ = nullptr;
    throw fail(std::string("mmap failed: ") + std::strerror(errno));
  }
  try {
    const auto* bytes = static_cast<const unsigned char*>(map_);
    std::uint64_t header_len = 0;
    for (int i = 7; i >= 0; --i) header_len = (header_len << 8) | bytes[i];
    if (header_len > map_size_ - 8 || header_len > (100u << 20)) {
      throw fail("header length " + std::to_string(header_len) + " does not fit in the file of " +
                 std::to_string(map_size_) + " bytes (not a safetensors file?)");
    }
    nlohmann::json header;
    try {
      header = nlohmann::json::parse(reinterpret_cast<const char*>(bytes + 8),
                                     reinterpret_cast<const char*>(bytes + 8 + header_len));
    } catch (const std::exception& e) {
      throw fail(std::string("header is not valid JSON: ") + e.what());
    }
    if (!header.is_object()) throw fail("header: expected a JSON object");
    const unsigned char* data = bytes + 8 + header_len;
    const std::size_t data_size = map_size_ - 8 - header_len;
    for (auto it = header.begin(); it != header.end(); ++it) {
      if (it.key() == "__metadata__") {
        if (!it.value().is_object()) throw fail("__metadata__: expected an object of strings");
        for (auto m = it.value().begin(); m != it.value().end(); ++m) {
          metadata_[m.key()] = m.value().is_string() ? m.value().get<std::string>() : m.value().dump();
        }
        continue;
      }
      const std::string where = "tensor '" + it.key() + "'";
      const auto& v = it.value();
      if (!v.is_object() || !v.contains("dtype") || !v["dtype"].is_string() || !v.contains("shape") ||
          !v["shape"].is_array() || !v.contains("data_offsets") || !v["data_offsets"].is_array() ||
          v["data_offsets"].size() != 2) {
        throw fail(where + ": expected {\"dtype\": str, \"shape\": [int], \"data_offsets\": [begin, end]}");
      }
      SafeTensor t;
      t.name = it.key();
      t.dtype = v["dtype"].get<std::string>();
      const std::size_t elem = safetensors_dtype_size(t.dtype);
      if (elem == 0) throw fail(where + ": unknown dtype '" + t.dtype + "'");
      for (const auto& d : v["shape"]) {
        if (!d.is_number_integer() || d.get<long long>() < 0) throw fail(where + ": shape: expected sizes >= 0");
        t.shape.push_back(d.get<std::int64_t>());
      }
      const auto begin = v["data_offsets"][0].get<std::uint64_t>();
      const auto end = v["data_offsets"][1].get<std::uint64_t>();
      if (begin > end || end > data_size) {
        throw fail(where + ": data_offsets [" + std::to_string(begin) + ", " + std::to_string(end) +
                   "] outside the data section of " + std::to_string(data_size) + " bytes (truncated file?)");
      }
      if (end - begin != static_cast<std::uint64_t>(t.numel()) * elem) {
        throw fail(where + ": " + std::to_string(end - begin) + " bytes for " + std::to_string(t.numel()) + " " +
                   t.dtype + " values");
      }
      t.data = data + begin;
      t.nbytes = end - begin;
      tensors_.emplace(t.name, std::move(t));
    }
  } catch (...) {
    ::munmap(map_, map_size_);
    map_ = nullptr;
    throw;
  }
}

SafetensorsFile::~SafetensorsFile() {
  if (map_) ::munmap(map_, map_size_);
}

const SafeTensor& SafetensorsFile::tensor(const std::string& name) const {
  auto it = tensors_.find(name);
  if (it == tensors_.end()) throw std::runtime_error(path_ + ": no tensor '" + name + "'");
  return it->second;
}

std::vector<std::string> SafetensorsFile::names() const {
  std::vector<std::string> out;
  for (const auto& [name, t] : tensors_) out.push_back(name);
  return out;
}

float half_to_float(std::uint16_t h) {
  const std::uint32_t sign = (h & 0x8000u) << 16;
  std::uint32_t exp = (h >> 10) & 0x1f;
  std::uint32_t mant = h & 0x3ffu;
  std::uint32_t bits;
  if (exp == 0x1f) {
    bits = sign | 0x7f800000u | (mant << 13);  // inf / nan
  } else if (exp == 0) {
    if (mant == 0) {
      bits = sign;
    } else {  // subnormal: normalise
      int e = -1;
      do {
        ++e;
        mant <<= 1;
      } while ((mant & 0x400u) == 0);
      bits = sign | (static_cast<std::uint32_t>(127 - 15 - e) << 23) | ((mant & 0x3ffu) << 13);
    }
  } else {
    bits = sign | ((exp + 127 - 15) << 23) | (mant << 13);
  }
  float f;
  std::memcpy(&f, &bits, 4);
  return f;
}

std::uint16_t float_to_half(float f) {
  std::uint32_t x;
  std::memcpy(&x, &f, 4);
  const std::uint16_t sign = static_cast<std::uint16_t>((x >> 16) & 0x8000u);
  const std::uint32_t abs = x & 0x7fffffffu;
  if (abs >= 0x7f800000u) return sign | 0x7c00u | (abs > 0x7f800000u ? 0x200u : 0u);
  if (abs >= 0x477ff000u) return sign | 0x7c00u;  // overflow to inf
  if (abs < 0x38800000u) {                        // subnormal or zero
    if (abs < 0x33000000u) return sign;
    const int shift = 113 - static_cast<int>(abs >> 23);
    const std::uint32_t mant = (abs & 0x7fffffu) | 0x800000u;
    std::uint32_t h = mant >> (shift + 13);
    const std::uint32_t rem = mant & ((1u << (shift + 13)) - 1);
    const std::uint32_t half = 1u << (shift + 12);
    if (rem > half || (rem == half && (h & 1))) ++h;
    return sign | static_cast<std::uint16_t>(h);
  }
  std::uint32_t h = ((abs - 0x38000000u) >> 13);
  const std::uint32_t rem = abs & 0x1fffu;
  if (rem > 0x1000u || (rem == 0x1000u && (h & 1))) ++h;
  return sign | static_cast<std::uint16_t>(h);
}

float bfloat16_to_float(std::uint16_t b) {
  const std::uint32_t bits = static_cast<std::uint32_t>(b) << 16;
  float f;
  std::memcpy(&f, &bits, 4);
  return f;
}

std::uint16_t float_to_bfloat16(float f) {
  std::uint32_t x;
  std::memcpy(&x, &f, 4);
  if ((x & 0x7fffffffu) > 0x7f800000u) return static_cast<std::uint16_t>((x >> 16) | 0x40u);  // nan
  x += 0x7fffu + ((x >> 16) & 1u);
  return static_cast<std::uint16_t>(x >> 16);
}

std::vector<float> SafetensorsFile::to_float32(const SafeTensor& t) const {
  std::vector<float> out(static_cast<std::size_t>(t.numel()));
  if (t.dtype == "F32") {
    std::memcpy(out.data(), t.data, t.nbytes);
  } else if (t.dtype == "F16" || t.dtype == "BF16") {
    const bool half = t.dtype == "F16";
    for (std::size_t i = 0; i < out.size(); ++i) {
      std::uint16_t v;
      std::memcpy(&v, t.data + 2 * i, 2);
      out[i] = half ? half_to_float(v) : bfloat16_to_float(v);
    }
  } else if (t.dtype == "F64") {
    for (std::size_t i = 0; i < out.size(); ++i) {
      double v;
      std::memcpy(&v, t.data + 8 * i, 8);
      out[i] = static_cast<float>(v);
    }
  } else {
    throw std::runtime_error(path_ + ": tensor '" + t.name + "': dtype " + t.dtype + " is not a float type");
  }
  return out;
}

void write_safetensors_bytes(const std::string& path, const std::vector<SafeTensorBytes>& tensors,
                             const std::map<std::string, std::string>& metadata) {
  nlohmann::json header = nlohmann::json::object();
  if (!metadata.empty()) header["__metadata__"] = metadata;
  std::uint64_t offset = 0;
  for (const auto& t : tensors) {
    const std::size_t elem = safetensors_dtype_size(t.dtype);
    if (elem == 0) throw std::invalid_argument("write_safetensors: tensor '" + t.name + "' has unknown dtype " + t.dtype);
    std::uint64_t n = 1;
    for (auto d : t.shape) n *= static_cast<std::uint64_t>(d);
    if (n * elem != t.bytes.size()) {
      throw std::invalid_argument("write_safetensors: tensor '" + t.name + "' has " + std::to_string(t.bytes.size()) +
                                  " bytes for its shape and dtype " + t.dtype);
    }
    const std::uint64_t end = offset + t.bytes.size();
    header[t.name] = {{"dtype", t.dtype}, {"shape", t.shape}, {"data_offsets", {offset, end}}};
    offset = end;
  }
  std::string text = header.dump();
  text.append((8 - text.size() % 8) % 8, ' ');  // keep the data 8-byte aligned
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) throw std::runtime_error(tmp + ": cannot write");
    unsigned char len[8];
    for (int i = 0; i < 8; ++i) len[i] = static_cast<unsigned char>(static_cast<std::uint64_t>(text.size()) >> (8 * i));
    f.write(reinterpret_cast<const char*>(len), 8);
    f.write(text.data(), static_cast<std::streamsize>(text.size()));
    for (const auto& t : tensors)
      f.write(reinterpret_cast<const char*>(t.bytes.data()), static_cast<std::streamsize>(t.bytes.size()));
    if (!f) throw std::runtime_error(tmp + ": write failed");
  }
  std::filesystem::rename(tmp, path);
}

void write_safetensors(const std::string& path, const std::vector<SafeTensorF32>& tensors,
                       const std::map<std::string, std::string>& metadata, const std::string& dtype) {
  if (dtype != "F32" && dtype != "F16" && dtype != "BF16")
    throw std::invalid_argument("write_safetensors: dtype must be F32, F16 or BF16, not " + dtype);
  std::vector<SafeTensorBytes> raw;
  raw.reserve(tensors.size());
  for (const auto& t : tensors) {
    std::int64_t n = 1;
    for (auto d : t.shape) n *= d;
    if (n != static_cast<std::int64_t>(t.values.size())) {
      throw std::invalid_argument("write_safetensors: tensor '" + t.name + "' has " +
                                  std::to_string(t.values.size()) + " values for its shape");
    }
    SafeTensorBytes r{t.name, dtype, t.shape, {}};
    if (dtype == "F32") {
      const auto* p = reinterpret_cast<const unsigned char*>(t.values.data());
      r.bytes.assign(p, p + t.values.size() * 4);
    } else {
      std::vector<std::uint16_t> bits(t.values.size());
      for (std::size_t i = 0; i < bits.size(); ++i)
        bits[i] = dtype == "F16" ? float_to_half(t.values[i]) : float_to_bfloat16(t.values[i]);
      const auto* p = reinterpret_cast<const unsigned char*>(bits.data());
      r.bytes.assign(p, p + bits.size() * 2);
    }
    raw.push_back(std::move(r));
  }
  write_safetensors_bytes(path, raw, metadata);
}

}  // namespace mic_support
