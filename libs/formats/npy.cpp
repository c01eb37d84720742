#include "mic/formats/npy.hpp"

#include <algorithm>
#include <cstdint>
#include <cstring>

#include "mic/base/io.hpp"
#include "mic/formats/pyliteral.hpp"

namespace mic_support {

using mic::base::InputError;
using mic::base::read_text;
using mic::base::write_atomic;

namespace {

const char kMagic[] = "\x93NUMPY";

bool host_is_little_endian() {
  const std::uint16_t one = 1;
  unsigned char first = 0;
  std::memcpy(&first, &one, 1);
  return first == 1;
}

template <class Stored>
Stored load_element(const char* p, bool swap) {
  char buf[sizeof(Stored)];
  std::memcpy(buf, p, sizeof(Stored));
  if (swap) std::reverse(buf, buf + sizeof(Stored));
  Stored v;
  std::memcpy(&v, buf, sizeof(Stored));
  return v;
}

template <class Scalar, class Stored>
Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> convert(const std::string& bytes,
                                                                                const NpyHeader& h,
                                                                                Eigen::Index rows,
                                                                                Eigen::Index cols) {
  const bool swap = h.big_endian == host_is_little_endian();
  Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> m(rows, cols);
  const char* data = bytes.data() + h.data_offset;
  for (Eigen::Index r = 0; r < rows; ++r) {
    for (Eigen::Index c = 0; c < cols; ++c) {
      // C order stores rows contiguously; Fortran order stores columns.
      const Eigen::Index k = h.fortran_order ? c * rows + r : r * cols + c;
      m(r, c) = static_cast<Scalar>(load_element<Stored>(data + k * sizeof(Stored), swap));
    }
  }
  return m;
}

template <class Scalar>
Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> read_matrix(const std::string& file) {
  const std::string bytes = read_text(file);
  const NpyHeader h = parse_npy_header(bytes, file);
  if (h.kind != 'f' || (h.item_size != 4 && h.item_size != 8))
    throw InputError(file, "descr", "dtype '" + h.descr + "': expected float32 or float64 ('<f4', '<f8')");
  if (h.shape.empty() || h.shape.size() > 2)
    throw InputError(file, "shape", "a " + std::to_string(h.shape.size()) + "-d array: expected a 1-d or 2-d array");
  const auto rows = static_cast<Eigen::Index>(h.shape.size() == 2 ? h.shape[0] : 1);
  const auto cols = static_cast<Eigen::Index>(h.shape.back());
  const std::size_t need = h.data_offset + h.count() * static_cast<std::size_t>(h.item_size);
  if (bytes.size() < need)
    throw InputError(file, "data", "truncated: " + std::to_string(bytes.size()) + " bytes, the header's shape needs " +
                                      std::to_string(need));
  if (h.item_size == 4) return convert<Scalar, float>(bytes, h, rows, cols);
  return convert<Scalar, double>(bytes, h, rows, cols);
}

}  // namespace

std::size_t NpyHeader::count() const {
  std::size_t n = 1;
  for (auto d : shape) n *= d;
  return n;
}

NpyHeader parse_npy_header(const std::string& bytes, const std::string& file) {
  if (bytes.size() < 10 || bytes.compare(0, 6, kMagic, 6) != 0)
    throw InputError(file, "magic", "not a .npy file (expected the \\x93NUMPY magic string)");
  const int major = static_cast<unsigned char>(bytes[6]);
  std::size_t len_bytes = 0;
  if (major == 1) {
    len_bytes = 2;
  } else if (major == 2 || major == 3) {
    len_bytes = 4;
  } else {
    throw InputError(file, "version", "format version " + std::to_string(major) + ".x: expected 1.0, 2.0 or 3.0");
  }
  if (bytes.size() < 8 + len_bytes) throw InputError(file, "header", "truncated header");
  std::size_t header_len = 0;
  for (std::size_t k = 0; k < len_bytes; ++k)
    header_len |= static_cast<std::size_t>(static_cast<unsigned char>(bytes[8 + k])) << (8 * k);
  NpyHeader h;
  h.data_offset = 8 + len_bytes + header_len;
  if (bytes.size() < h.data_offset) throw InputError(file, "header", "truncated header");
  const nlohmann::json dict = parse_python_literal(bytes.substr(8 + len_bytes, header_len), file + ": header");
  if (!dict.is_object()) throw InputError(file, "header", "expected a dict");
  const auto descr = dict.find("descr");
  if (descr == dict.end() || !descr->is_string())
    throw InputError(file, "header.descr", "missing; expected a dtype string such as '<f4'");
  h.descr = descr->get<std::string>();
  if (h.descr.size() < 3) throw InputError(file, "header.descr", "'" + h.descr + "': expected e.g. '<f4'");
  const char order = h.descr[0];
  if (order != '<' && order != '>' && order != '|' && order != '=')
    throw InputError(file, "header.descr", "'" + h.descr + "': expected a byte-order character first");
  h.big_endian = order == '>' || (order == '=' && !host_is_little_endian());
  h.kind = h.descr[1];
  try {
    h.item_size = std::stoi(h.descr.substr(2));
  } catch (const std::exception&) {
    throw InputError(file, "header.descr", "'" + h.descr + "': expected an item size after the kind");
  }
  const auto fortran = dict.find("fortran_order");
  if (fortran == dict.end() || !fortran->is_boolean())
    throw InputError(file, "header.fortran_order", "missing; expected True or False");
  h.fortran_order = fortran->get<bool>();
  const auto shape = dict.find("shape");
  if (shape == dict.end() || !shape->is_array())
    throw InputError(file, "header.shape", "missing; expected a tuple of integers");
  for (const auto& d : *shape) {
    if (!d.is_number_integer() || d.get<long long>() < 0)
      throw InputError(file, "header.shape", "expected non-negative integers, found " + shape->dump());
    h.shape.push_back(d.get<std::size_t>());
  }
  return h;
}

MatrixRF read_npy_float(const std::string& file) { return read_matrix<float>(file); }
MatrixRD read_npy_double(const std::string& file) { return read_matrix<double>(file); }

void write_npy(const std::string& file, const MatrixRF& m) {
  if (!host_is_little_endian()) throw InputError(file, "", "write_npy supports little-endian hosts only");
  std::string header = "{'descr': '<f4', 'fortran_order': False, 'shape': (" + std::to_string(m.rows()) + ", " +
                       std::to_string(m.cols()) + "), }";
  // Pad with spaces and a newline so that the data starts on a 64-byte boundary.
  const std::size_t unpadded = 10 + header.size() + 1;
  header.append((64 - unpadded % 64) % 64, ' ');
  header += '\n';
  std::string out(kMagic, 6);
  out += '\x01';
  out += '\x00';
  out += static_cast<char>(header.size() & 0xFF);
  out += static_cast<char>((header.size() >> 8) & 0xFF);
  out += header;
  out.append(reinterpret_cast<const char*>(m.data()), static_cast<std::size_t>(m.size()) * sizeof(float));
  write_atomic(file, out);
}

}  // namespace mic_support
