#pragma once
// Owning handles for matio's file and variable pointers (MATLAB v5 files:
// io/flat_table.cpp, io/map_mat.cpp). Internal to io.
#include <matio.h>

#include <memory>

namespace magvis::io {

struct MatCloser {
  void operator()(mat_t* m) const { Mat_Close(m); }
};
struct MatVarFree {
  void operator()(matvar_t* v) const { Mat_VarFree(v); }
};
using MatFile = std::unique_ptr<mat_t, MatCloser>;
using MatVar = std::unique_ptr<matvar_t, MatVarFree>;

}  // namespace magvis::io
