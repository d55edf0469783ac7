#pragma once
// Owning handles for matio's file and variable pointers (MATLAB v5 files:
// io/flat_table.cpp, io/map_mat.cpp). Internal to io.
#include <matio.h>

#include <memory>
#include <string>

#include "magvis/core/result.hpp"

namespace magvis::io {

/// Checks the data element tags of a MATLAB v5 file before matio reads it:
/// matio allocates the byte count a tag declares before reading the bytes, so
/// a corrupt count (4 GiB in a 3 KB file) is refused here, naming the file,
/// the element's offset and its count. Every element must fit in the file and
/// every element inside a matrix in that matrix (compressed elements are
/// checked as a whole: their content is zlib data). io/flat_table.cpp.
Result<void> checkMat5Elements(const std::string& path);

struct MatCloser {
  void operator()(mat_t* m) const { Mat_Close(m); }
};
struct MatVarFree {
  void operator()(matvar_t* v) const { Mat_VarFree(v); }
};
using MatFile = std::unique_ptr<mat_t, MatCloser>;
using MatVar = std::unique_ptr<matvar_t, MatVarFree>;

}  // namespace magvis::io
