#pragma once
// A compile-time slice of a state vector: states [idx, idx + dim).
namespace magvis {

struct Block {
  int idx;
  int dim;
  constexpr int end() const { return idx + dim; }
};

}  // namespace magvis
