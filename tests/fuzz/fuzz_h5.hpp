#pragma once
// After an input, every HDF5 file and object magvis opened is closed again:
// an identifier left open on some path keeps its file, metadata and chunk
// cache alive (memory that grows with every such input).
#include <hdf5.h>

#include <cstdio>
#include <cstdlib>

namespace magvis::fuzz {

inline void checkNoOpenHdf5Objects() {
  const ssize_t n = H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL);
  if (n > 0) {
    std::fprintf(stderr, "%zd HDF5 objects are still open after the input\n", n);
    std::abort();
  }
}

}  // namespace magvis::fuzz
