// NumPy .npy files (format versions 1.0, 2.0 and 3.0), read properly: the
// header's dtype (float32 or float64, either byte order), fortran_order and
// shape are honoured, so a matrix saved by numpy in any layout loads the same.
// Used for GloVe vectors, CLIP text/view embeddings and embedding caches.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace mic_support {

using MatrixRF = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using MatrixRD = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

struct NpyHeader {
  std::string descr;         // as written, e.g. "<f4"
  char kind = 'f';           // numpy kind character: 'f' float, 'i' int, ...
  int item_size = 0;         // bytes per element
  bool big_endian = false;
  bool fortran_order = false;
  std::vector<std::size_t> shape;
  std::size_t data_offset = 0;  // where the elements start in the file

  std::size_t count() const;  // product of shape (1 for a 0-d array)
};

// Parses the magic string and header of a .npy held in `bytes`. Errors
// (InputError) name `file`, the header field and what was expected.
NpyHeader parse_npy_header(const std::string& bytes, const std::string& file);

// A 1-D (read as one row) or 2-D float32/float64 array, converted to the
// requested scalar type, as a row-major matrix indexed [row][col] as in numpy.
MatrixRF read_npy_float(const std::string& file);
MatrixRD read_npy_double(const std::string& file);

// Writes a little-endian float32 C-order .npy (format 1.0), atomically.
void write_npy(const std::string& file, const MatrixRF& m);

}  // namespace mic_support
