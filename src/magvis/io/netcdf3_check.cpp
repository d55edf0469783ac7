#include "magvis/io/netcdf3_check.hpp"

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <vector>

namespace magvis::io {

// The header as the netCDF classic format specification lays it out (NetCDF
// User's Guide, Appendix B "File Format Specifications"; CDF-5 in PnetCDF's
// "CDF-5 file format specification"), all big-endian:
//
//   header    = magic numrecs dim_list gatt_list var_list
//   dim_list  = ABSENT | NC_DIMENSION nelems [dim ...]    dim  = name dim_length
//   att_list  = ABSENT | NC_ATTRIBUTE nelems [attr ...]   attr = name nc_type nelems [values] padding
//   var_list  = ABSENT | NC_VARIABLE nelems [var ...]
//   var       = name nelems [dimid ...] vatt_list nc_type vsize begin
//   name      = nelems namestring padding                 ABSENT = ZERO ZERO
//
// NON_NEG fields (nelems, numrecs, dim_length, dimid, vsize) are 4 bytes, 8
// in CDF-5; tags and nc_type are 4 bytes; begin is 4 bytes in CDF-1, 8 in
// CDF-2 and CDF-5. libnetcdf (4.9) reads this with a stream that allocates,
// and zeroes, by each count before reading what it counts (a variable of
// 2^32 - 1 dimensions is some 80 GB of dimids and shapes); GDAL's netCDF
// driver copies names into NC_MAX_NAME + 1 buffers. So every count is bounded
// here by the bytes left before anything is looped over, by the smallest
// encoding of what it counts, and nothing is allocated by a count: the
// cursor holds one window of the file at a time.
//
// Only bounds and structure are checked, not what libnetcdf checks itself
// (variable offsets against the file, where in a variable's shape the
// unlimited dimension is, how many there are) nor what it tolerates: numrecs is any value
// (classic files hold up to 2^32 - 2 records, beyond the spec's NON_NEG), so
// is a dimension's length (CDF-2 allows 2^32 - 4), vsize and begin; a list of
// no elements is absent whatever its tag, as libnetcdf reads it. Stricter
// than libnetcdf 4.9, as the specification is: a header past the end of the
// file (libnetcdf reads zeros there), a name longer than NC_MAX_NAME, a
// variable of more than NC_MAX_VAR_DIMS dimensions (later libnetcdf refuses
// it too), CDF-5's types in CDF-1 and CDF-2 (libnetcdf never writes them).

namespace {

constexpr std::uint64_t kMaxHeaderBytes = std::uint64_t{64} << 20;  // read no further
constexpr std::uint64_t kWindowBytes = std::uint64_t{64} << 10;     // read at a time
constexpr std::uint64_t kMaxName = 256;                             // NC_MAX_NAME
constexpr std::uint64_t kMaxVarDims = 1024;                         // NC_MAX_VAR_DIMS
constexpr std::uint32_t kDimensionTag = 0x0A, kVariableTag = 0x0B, kAttributeTag = 0x0C;

// The version byte of a netCDF-3 signature (1, 2 or 5), else 0.
int signatureVersion(const unsigned char* magic) {
  if (magic[0] != 'C' || magic[1] != 'D' || magic[2] != 'F') return 0;
  return (magic[3] == 1 || magic[3] == 2 || magic[3] == 5) ? magic[3] : 0;
}

int signatureVersion(std::istream& in) {
  unsigned char magic[4] = {};
  if (!in.read(reinterpret_cast<char*>(magic), sizeof magic)) return 0;
  return signatureVersion(magic);
}

// Bytes of the file from its start, at most kMaxHeaderBytes of them, through
// one window of at most kWindowBytes that moves forward as they are taken.
class Cursor {
 public:
  Cursor(std::istream& in, std::uint64_t file_size)
      : in_(in), file_size_(file_size), limit_(std::min(file_size, kMaxHeaderBytes)) {}

  std::uint64_t pos() const { return pos_; }
  std::uint64_t left() const { return limit_ - pos_; }  ///< of the bytes this cursor reads
  std::uint64_t fileSize() const { return file_size_; }
  bool cut() const { return limit_ < file_size_; }  ///< the file goes on past kMaxHeaderBytes
  bool ioError() const { return io_error_; }

  /// The next n bytes (n at most kWindowBytes), or nullptr when fewer are
  /// left or the file cannot be read.
  const unsigned char* take(std::uint64_t n) {
    if (n > left() || n > kWindowBytes) return nullptr;
    if (pos_ < base_ || pos_ + n > base_ + window_.size()) {
      if (!load()) return nullptr;
    }
    const unsigned char* p = window_.data() + (pos_ - base_);
    pos_ += n;
    return p;
  }
  /// Steps over n bytes, false (and no step) when fewer are left.
  bool skip(std::uint64_t n) {
    if (n > left()) return false;
    pos_ += n;
    return true;
  }

 private:
  bool load() {
    const std::uint64_t len = std::min(left(), kWindowBytes);
    window_.resize(static_cast<std::size_t>(len));
    in_.clear();
    in_.seekg(static_cast<std::streamoff>(pos_));
    in_.read(reinterpret_cast<char*>(window_.data()), static_cast<std::streamsize>(len));
    if (!in_ || static_cast<std::uint64_t>(in_.gcount()) != len) {
      io_error_ = true;
      window_.clear();
      return false;
    }
    base_ = pos_;
    return true;
  }

  std::istream& in_;
  std::uint64_t file_size_, limit_;
  std::uint64_t pos_ = 0, base_ = 0;
  std::vector<unsigned char> window_;  ///< the file's bytes from base_
  bool io_error_ = false;
};

// The external size of an nc_type (0: not one of `version`'s types) and its name.
std::uint64_t typeSize(std::uint32_t type, int version) {
  switch (type) {
    case 1:
    case 2: return 1;  // byte, char
    case 3: return 2;  // short
    case 4:
    case 5: return 4;  // int, float
    case 6: return 8;  // double
    default: break;
  }
  if (version != 5) return 0;
  switch (type) {
    case 7: return 1;  // ubyte
    case 8: return 2;  // ushort
    case 9: return 4;  // uint
    case 10:
    case 11: return 8;  // int64, uint64
    default: return 0;
  }
}

const char* typeName(std::uint32_t type) {
  static const char* const kNames[] = {"byte",  "char",   "short", "int",   "float", "double",
                                       "ubyte", "ushort", "uint",  "int64", "uint64"};
  return type >= 1 && type <= 11 ? kNames[type - 1] : "unknown";
}

std::uint64_t padded(std::uint64_t n) { return (n + 3) / 4 * 4; }

// A name from the file for a message: control bytes shown as '?'.
std::string printable(const unsigned char* p, std::uint64_t n) {
  std::string s(reinterpret_cast<const char*>(p), static_cast<std::size_t>(n));
  for (char& c : s)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) c = '?';
  return s;
}

std::string hex32(std::uint32_t v) {
  static const char kDigits[] = "0123456789ABCDEF";
  std::string s = "0x00000000";
  for (int k = 0; k < 8; ++k) s[static_cast<std::size_t>(9 - k)] = kDigits[(v >> (4 * k)) & 0xF];
  return s;
}

class HeaderCheck {
 public:
  HeaderCheck(Cursor& cur, int version)
      : cur_(cur), version_(version), non_neg_(version == 5 ? 8 : 4), begin_(version == 1 ? 4 : 8) {}

  // False with message() set at the first fault.
  bool run() {
    item_.clear();
    if (!cur_.skip(4)) return truncated("magic");
    std::uint64_t numrecs = 0;
    if (!nonNeg(numrecs, "numrecs")) return false;
    if (!list(kDimensionTag, "dim_list", "the header", "dimensions", 2 * non_neg_, ndims_)) return false;
    for (std::uint64_t d = 0; d < ndims_; ++d) {
      const std::string label = "dimension " + std::to_string(d + 1);
      std::string quoted;
      item_ = label;
      if (!name(quoted)) return false;
      item_ = label + quoted;
      std::uint64_t length = 0;
      if (!nonNeg(length, "length")) return false;
    }
    item_.clear();
    if (!attributes("the header", "global attribute ", "")) return false;
    std::uint64_t nvars = 0;
    // name, ndims, an ABSENT vatt_list, nc_type, vsize, begin
    const std::uint64_t min_var = non_neg_ + non_neg_ + (4 + non_neg_) + 4 + non_neg_ + begin_;
    if (!list(kVariableTag, "var_list", "the header", "variables", min_var, nvars)) return false;
    for (std::uint64_t v = 0; v < nvars; ++v)
      if (!variable(v)) return false;
    return true;
  }

  const std::string& message() const { return message_; }
  bool corrupt() const { return corrupt_; }

 private:
  // The field `field` of the current item does not fit in what is left.
  bool truncated(const std::string& field) {
    const std::string at = "the " + field + (item_.empty() ? "" : " of " + item_);
    corrupt_ = !cur_.cut() && !cur_.ioError();
    if (cur_.ioError())
      message_ = "cannot be read (at " + at + ")";
    else if (cur_.cut())
      message_ = "a netCDF-3 header longer than the 64 MiB magvis reads (" + at + " is past them)";
    else
      message_ = "the header runs past the end of the file (" + std::to_string(cur_.fileSize()) + " bytes) at " + at;
    return false;
  }

  bool fail(const std::string& what) {
    corrupt_ = true;
    message_ = what;
    return false;
  }

  // `count` elements of at least `min_size` bytes each fit in the bytes left.
  bool fits(std::uint64_t count, std::uint64_t min_size, const std::string& owner, const std::string& what) {
    if (count <= cur_.left() / min_size) return true;
    const std::string text = owner + " declares " + std::to_string(count) + " " + what + ", " +
                             std::to_string(cur_.left()) + " bytes are left";
    if (cur_.cut() && count <= (cur_.fileSize() - cur_.pos()) / min_size) {
      message_ = "a netCDF-3 header longer than the 64 MiB magvis reads (" + text + " of the first 64 MiB)";
      corrupt_ = false;
      return false;
    }
    return fail(text);
  }

  bool u32(std::uint32_t& v, const char* field) {
    const unsigned char* p = cur_.take(4);
    if (!p) return truncated(field);
    v = (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) | p[3];
    return true;
  }

  // A NON_NEG field (nelems, lengths, dimids, vsize): 4 bytes, 8 in CDF-5.
  bool nonNeg(std::uint64_t& v, const char* field) {
    const unsigned char* p = cur_.take(non_neg_);
    if (!p) return truncated(field);
    v = 0;
    for (std::uint64_t k = 0; k < non_neg_; ++k) v = (v << 8) | p[k];
    return true;
  }

  // A list's tag and nelems; `count` 0 for an absent list. `owner` declares
  // `count` `what`s of at least `min_elem` bytes each.
  bool list(std::uint32_t tag, const char* list_name, const std::string& owner, const char* what,
            std::uint64_t min_elem, std::uint64_t& count) {
    const std::string field = std::string(list_name);
    std::uint32_t got = 0;
    if (!u32(got, (field + " tag").c_str())) return false;
    if (!nonNeg(count, (field + " nelems").c_str())) return false;
    if (count == 0) return true;  // ABSENT
    if (got != tag) {
      const char* want = tag == kDimensionTag ? "NC_DIMENSION" : tag == kVariableTag ? "NC_VARIABLE" : "NC_ATTRIBUTE";
      return fail("the tag of the " + field + (item_.empty() ? "" : " of " + item_) + " is " + hex32(got) + ", not " +
                  want + " (" + hex32(tag) + "), with nelems " + std::to_string(count));
    }
    return fits(count, min_elem, owner, what);
  }

  // The current item's name, quoted: " 'lat'".
  bool name(std::string& quoted) {
    std::uint64_t n = 0;
    if (!nonNeg(n, "name length")) return false;
    if (n > kMaxName)
      return fail("the name of " + item_ + " is " + std::to_string(n) + " bytes long, more than NC_MAX_NAME (256)");
    const unsigned char* p = cur_.take(padded(n));
    if (!p) return truncated("name");
    quoted = " '" + printable(p, n) + "'";
    return true;
  }

  bool ncType(std::uint64_t& size, std::uint32_t& type) {
    if (!u32(type, "nc_type")) return false;
    size = typeSize(type, version_);
    if (size == 0)
      return fail("the nc_type of " + item_ + " is " + std::to_string(type) + ", not one of CDF-" +
                  std::to_string(version_) + "'s types (1 to " + (version_ == 5 ? "11" : "6") + ")");
    return true;
  }

  // An att_list; `label` + index names each attribute, `of` follows it.
  bool attributes(const std::string& owner, const std::string& label, const std::string& of) {
    std::uint64_t count = 0;
    const std::string saved = item_;
    if (!list(kAttributeTag, of.empty() ? "gatt_list" : "vatt_list", owner,
              of.empty() ? "global attributes" : "attributes", non_neg_ + 4 + non_neg_, count))
      return false;
    for (std::uint64_t a = 0; a < count; ++a) {
      const std::string numbered = label + std::to_string(a + 1);
      std::string quoted;
      item_ = numbered + of;
      if (!name(quoted)) return false;
      item_ = numbered + quoted + of;
      std::uint64_t size = 0, nelems = 0;
      std::uint32_t type = 0;
      if (!ncType(size, type)) return false;
      if (!nonNeg(nelems, "nelems")) return false;
      if (!fits(nelems, size, item_,
                std::string("values of type ") + typeName(type) + " (" + std::to_string(size) +
                    (size == 1 ? " byte each)" : " bytes each)")))
        return false;
      if (!cur_.skip(padded(nelems * size))) return truncated("values");
    }
    item_ = saved;
    return true;
  }

  bool variable(std::uint64_t v) {
    const std::string label = "variable " + std::to_string(v + 1);
    std::string quoted;
    item_ = label;
    if (!name(quoted)) return false;
    const std::string var = label + quoted;
    item_ = var;
    std::uint64_t rank = 0;
    if (!nonNeg(rank, "nelems (number of dimensions)")) return false;
    if (!fits(rank, non_neg_, var, "dimensions")) return false;
    if (rank > kMaxVarDims)
      return fail(var + " declares " + std::to_string(rank) + " dimensions, more than NC_MAX_VAR_DIMS (1024)");
    for (std::uint64_t k = 0; k < rank; ++k) {
      std::uint64_t dimid = 0;
      if (!nonNeg(dimid, "dimids")) return false;
      if (dimid >= ndims_)
        return fail(var + " has dimid " + std::to_string(dimid) + " as its dimension " + std::to_string(k + 1) +
                    ", the header declares " + std::to_string(ndims_) + " dimensions" +
                    (ndims_ ? " (dimids 0 to " + std::to_string(ndims_ - 1) + ")" : ""));
    }
    if (!attributes(var, "attribute ", " of " + var)) return false;
    std::uint64_t size = 0, vsize = 0;
    std::uint32_t type = 0;
    if (!ncType(size, type)) return false;
    if (!nonNeg(vsize, "vsize")) return false;
    if (!cur_.take(begin_)) return truncated("begin");
    return true;
  }

  Cursor& cur_;
  int version_;
  std::uint64_t non_neg_, begin_;  ///< bytes of a NON_NEG field and of begin
  std::uint64_t ndims_ = 0;        ///< the header's dimensions
  std::string item_;               ///< what is being read, for messages: "variable 2 'crs'"
  std::string message_;
  bool corrupt_ = false;
};

}  // namespace

bool hasNetcdf3Signature(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return signatureVersion(in) != 0;
}

Result<void> checkNetcdf3Header(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  const int version = signatureVersion(in);
  if (version == 0) return {};
  std::error_code ec;
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) return Error{path + ": cannot be read (" + ec.message() + ")"};
  Cursor cur(in, static_cast<std::uint64_t>(size));
  HeaderCheck check(cur, version);
  if (check.run()) return {};
  if (check.corrupt()) return Error{path + ": a corrupt netCDF-3 header (" + check.message() + ")"};
  return Error{path + ": " + check.message()};
}

}  // namespace magvis::io
