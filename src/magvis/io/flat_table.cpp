#include "magvis/io/flat_table.hpp"

#include "magvis/io/matio_handles.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <functional>
#include <memory>
#include <sstream>

namespace magvis::io {

namespace {

// The first bytes of the file (fewer when it is shorter).
std::string head(const std::string& path, std::size_t n) {
  std::ifstream f(path, std::ios::binary);
  std::string s(n, '\0');
  f.read(s.data(), static_cast<std::streamsize>(n));
  s.resize(static_cast<std::size_t>(f.gcount()));
  return s;
}

std::string trim(const std::string& s) {
  std::size_t a = 0, b = s.size();
  while (a < b && std::isspace(static_cast<unsigned char>(s[a]))) ++a;
  while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1]))) --b;
  std::string t = s.substr(a, b - a);
  if (t.size() >= 2 && t.front() == '"' && t.back() == '"') t = t.substr(1, t.size() - 2);
  return t;
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::size_t start = 0;
  for (;;) {
    const std::size_t c = line.find(',', start);
    out.push_back(trim(line.substr(start, c == std::string::npos ? std::string::npos : c - start)));
    if (c == std::string::npos) break;
    start = c + 1;
  }
  return out;
}

bool isNanWord(const std::string& s) {
  if (s.size() != 3) return false;
  return std::tolower(static_cast<unsigned char>(s[0])) == 'n' &&
         std::tolower(static_cast<unsigned char>(s[1])) == 'a' && std::tolower(static_cast<unsigned char>(s[2])) == 'n';
}

Result<std::map<std::string, VecX>> readCsv(const std::string& path) {
  std::ifstream f(path);
  if (!f) return Error{path + ": cannot be opened"};
  std::string line;
  std::size_t line_no = 0;
  std::vector<std::string> names;
  while (names.empty() && std::getline(f, line)) {
    ++line_no;
    // A UTF-8 byte order mark (spreadsheet exports) starts the file, not the first name.
    if (line_no == 1 && line.compare(0, 3, "\xEF\xBB\xBF") == 0) line.erase(0, 3);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (trim(line).empty()) continue;
    names = split(line);
  }
  if (names.empty()) return Error{path + ": no header row (a CSV flight starts with a row of column names)"};
  for (std::size_t k = 0; k < names.size(); ++k) {
    if (names[k].empty())
      return Error{path + ": line " + std::to_string(line_no) + ": column " + std::to_string(k + 1) +
                   " of the header has no name"};
    for (std::size_t j = 0; j < k; ++j)
      if (names[j] == names[k])
        return Error{path + ": line " + std::to_string(line_no) + ": column '" + names[k] + "' is named twice"};
  }
  std::vector<std::vector<double>> cols(names.size());
  while (std::getline(f, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (trim(line).empty()) continue;
    const std::vector<std::string> fields = split(line);
    if (fields.size() != names.size())
      return Error{path + ": line " + std::to_string(line_no) + " has " + std::to_string(fields.size()) +
                   " fields, the header " + std::to_string(names.size())};
    for (std::size_t k = 0; k < fields.size(); ++k) {
      const std::string& s = fields[k];
      double v = std::nan("");
      if (!s.empty() && !isNanWord(s)) {
        char* end = nullptr;
        v = std::strtod(s.c_str(), &end);
        if (end == s.c_str() || *end != '\0')
          return Error{path + ": line " + std::to_string(line_no) + ", column '" + names[k] + "': '" + s +
                       "' is not a number"};
      }
      cols[k].push_back(v);
    }
  }
  std::map<std::string, VecX> out;
  for (std::size_t k = 0; k < names.size(); ++k)
    out[names[k]] = Eigen::Map<const VecX>(cols[k].data(), static_cast<Eigen::Index>(cols[k].size()));
  return out;
}

// A numeric vector (or scalar) variable as doubles; none for anything else.
std::optional<VecX> matVector(const matvar_t* v) {
  if (v == nullptr || v->rank != 2 || v->isComplex) return std::nullopt;
  const std::size_t n = v->dims[0] * v->dims[1];
  if (v->dims[0] != 1 && v->dims[1] != 1) return std::nullopt;
  VecX out(static_cast<Eigen::Index>(n));
  if (n == 0) return out;
  if (v->data == nullptr) return std::nullopt;
  if (v->data_type == MAT_T_DOUBLE) {
    std::memcpy(out.data(), v->data, n * sizeof(double));
  } else if (v->data_type == MAT_T_SINGLE) {
    const auto* p = static_cast<const float*>(v->data);
    for (std::size_t i = 0; i < n; ++i) out[static_cast<Eigen::Index>(i)] = p[i];
  } else {
    return std::nullopt;
  }
  return out;
}

Result<std::map<std::string, VecX>> readMat5(const std::string& path) {
  if (auto r = checkMat5Elements(path); !r) return r.error();
  MatFile mat(Mat_Open(path.c_str(), MAT_ACC_RDONLY));
  if (!mat) return Error{path + ": matio cannot open it as a MATLAB file"};
  std::vector<std::string> vars;
  for (;;) {
    MatVar info(Mat_VarReadNextInfo(mat.get()));
    if (!info) break;
    if (info->name) vars.emplace_back(info->name);
  }
  std::map<std::string, VecX> out;
  for (const std::string& name : vars) {
    MatVar v(Mat_VarRead(mat.get(), name.c_str()));
    if (!v) return Error{path + ": variable '" + name + "' cannot be read"};
    if (v->class_type == MAT_C_STRUCT) {
      // MagNav.jl's MATLAB companion: struct traj (by name) and ins_data (ins_ prefix).
      const std::string prefix = name == "ins_data" ? "ins_" : "";
      const unsigned nf = Mat_VarGetNumberOfFields(v.get());
      char* const* fields = Mat_VarGetStructFieldnames(v.get());
      for (unsigned k = 0; k < nf; ++k) {
        if (!fields || !fields[k]) continue;
        const matvar_t* fv = Mat_VarGetStructFieldByName(v.get(), fields[k], 0);
        if (auto c = matVector(fv)) out[prefix + fields[k]] = std::move(*c);
      }
      continue;
    }
    if (auto c = matVector(v.get())) out[name] = std::move(*c);
  }
  return out;
}

Result<void> writeCsv(const std::string& path, const std::vector<std::pair<std::string, VecX>>& columns) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) return Error{path + ": cannot be written"};
  for (std::size_t k = 0; k < columns.size(); ++k) std::fprintf(f, "%s%s", k ? "," : "", columns[k].first.c_str());
  std::fputc('\n', f);
  const Eigen::Index n = columns.empty() ? 0 : columns.front().second.size();
  for (Eigen::Index i = 0; i < n; ++i) {
    for (std::size_t k = 0; k < columns.size(); ++k) {
      const double v = columns[k].second[i];
      if (std::isnan(v))
        std::fprintf(f, "%sNaN", k ? "," : "");
      else
        std::fprintf(f, "%s%.17g", k ? "," : "", v);
    }
    std::fputc('\n', f);
  }
  const bool ok = std::ferror(f) == 0;
  if (std::fclose(f) != 0 || !ok) return Error{path + ": write failed"};
  return {};
}

Result<void> writeMat5(const std::string& path, const std::vector<std::pair<std::string, VecX>>& columns) {
  MatFile mat(Mat_CreateVer(path.c_str(), nullptr, MAT_FT_MAT5));
  if (!mat) return Error{path + ": cannot be created as a MATLAB v5 file"};
  for (const auto& [name, v] : columns) {
    std::size_t dims[2] = {static_cast<std::size_t>(v.size()), 1};
    MatVar var(Mat_VarCreate(name.c_str(), MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, const_cast<double*>(v.data()),
                             MAT_F_DONT_COPY_DATA));
    if (!var || Mat_VarWrite(mat.get(), var.get(), MAT_COMPRESSION_NONE) != 0)
      return Error{path + ": variable '" + name + "' cannot be written"};
  }
  return {};
}

}  // namespace

Result<void> checkMat5Elements(const std::string& path) {
  // Level 5 MAT-file: a 128-byte header (bytes 126..127 "IM" when written
  // little-endian, "MI" big-endian), then data elements: a tag of two 32-bit
  // words (type, byte count) and the bytes padded to 8, or a small element
  // (count <= 4 in the upper half of the first word, data in the second).
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error{path + ": cannot be opened"};
  in.seekg(0, std::ios::end);
  const auto size = static_cast<std::uint64_t>(in.tellg());
  char header[128];
  in.seekg(0);
  if (size < 128 || !in.read(header, 128)) return Error{path + ": shorter than a MATLAB v5 header (128 bytes)"};
  const bool swap = header[126] == 'M' && header[127] == 'I';
  if (!swap && !(header[126] == 'I' && header[127] == 'M')) return {};  // not v5: matio says what it is
  const auto word = [&](const unsigned char* b) {
    return swap ? (std::uint32_t{b[0]} << 24 | std::uint32_t{b[1]} << 16 | std::uint32_t{b[2]} << 8 | b[3])
                : (std::uint32_t{b[3]} << 24 | std::uint32_t{b[2]} << 16 | std::uint32_t{b[1]} << 8 | b[0]);
  };
  constexpr std::uint32_t kMatrix = 14, kCompressed = 15;
  // A matrix's dimensions (its second element), against its size: matio
  // allocates the product of the dimensions before reading the values, and
  // every value, cell or struct element but a sparse matrix's takes at least a
  // byte of the matrix.
  const auto matrixDims = [&](std::uint64_t at, std::uint64_t body, std::uint64_t n) -> Result<void> {
    unsigned char head[24];
    in.seekg(static_cast<std::streamoff>(body));
    if (n < 24 || !in.read(reinterpret_cast<char*>(head), 24)) return {};  // matio says what is wrong
    if (word(head) != 6 || word(head + 4) != 8 || word(head + 16) != 5) return {};
    const std::uint32_t cls = word(head + 8) & 0xFF, dims_bytes = word(head + 20);
    constexpr std::uint32_t kSparse = 5;
    if (dims_bytes % 4 != 0 || dims_bytes > n - 24) return {};  // walk() refuses the count
    std::vector<unsigned char> d(dims_bytes);
    if (!in.read(reinterpret_cast<char*>(d.data()), static_cast<std::streamsize>(dims_bytes))) return {};
    double values = 1.0;
    std::string shape;
    for (std::uint32_t k = 0; k < dims_bytes; k += 4) {
      const auto v = static_cast<std::int32_t>(word(d.data() + k));
      shape += (shape.empty() ? "" : " x ") + std::to_string(v);
      values *= v;
    }
    if (values < 0.0 || (cls != kSparse && values > static_cast<double>(n)))
      return Error{path + ": MATLAB matrix at offset " + std::to_string(at) + " declares dimensions " + shape + " in " +
                   std::to_string(n) + " bytes"};
    return {};
  };
  // The elements in [begin, end); a matrix's elements are walked in turn.
  const std::function<Result<void>(std::uint64_t, std::uint64_t, int)> walk =
      [&](std::uint64_t begin, std::uint64_t end, int depth) -> Result<void> {
    if (depth > 32) return Error{path + ": MATLAB elements nested deeper than 32 at offset " + std::to_string(begin)};
    for (std::uint64_t at = begin; at + 8 <= end;) {
      unsigned char tag[8];
      in.seekg(static_cast<std::streamoff>(at));
      if (!in.read(reinterpret_cast<char*>(tag), 8)) return Error{path + ": cannot read offset " + std::to_string(at)};
      const std::uint32_t w0 = word(tag), w1 = word(tag + 4);
      if ((w0 >> 16) != 0) {  // small element
        at += 8;
        continue;
      }
      const std::uint64_t body = at + 8, n = w1;
      if (n > end - body)
        return Error{path + ": MATLAB data element at offset " + std::to_string(at) + " declares " + std::to_string(n) +
                     " bytes, " + std::to_string(end - body) + " remain in " +
                     (depth == 0 ? "the file" : "the matrix holding it")};
      if (w0 == kMatrix) {
        if (auto r = matrixDims(at, body, n); !r) return r;
        if (auto r = walk(body, body + n, depth + 1); !r) return r;
      }
      at = body + (w0 == kCompressed ? n : (n + 7) / 8 * 8);
    }
    return {};
  };
  return walk(128, size, 0);
}

const char* toString(FlatFormat f) {
  switch (f) {
    case FlatFormat::kHdf5: return "HDF5";
    case FlatFormat::kCsv: return "CSV";
    case FlatFormat::kMat5: return "MATLAB v5";
  }
  return "?";
}

const char* columnWord(FlatFormat f) {
  switch (f) {
    case FlatFormat::kHdf5: return "dataset";
    case FlatFormat::kCsv: return "column";
    case FlatFormat::kMat5: return "variable";
  }
  return "column";
}

Result<FlatTable> FlatTable::open(const std::string& path) {
  const std::string h = head(path, 128);
  if (h.empty()) {
    std::ifstream probe(path);
    if (!probe) return Error{path + ": cannot be opened"};
    return Error{path + ": empty file"};
  }
  static const std::string kHdf5Signature("\x89HDF\r\n\x1a\n", 8);
  const bool mat = h.compare(0, 6, "MATLAB") == 0;
  // MATLAB v7.3 files are HDF5 behind a 512-byte header (version 0x0200).
  const bool mat73 = mat && h.size() >= 128 &&
                     static_cast<unsigned char>(h[124]) * 256 + static_cast<unsigned char>(h[125]) == 0x0200;
  const bool mat73_swapped = mat && h.size() >= 128 &&
                             static_cast<unsigned char>(h[125]) * 256 + static_cast<unsigned char>(h[124]) == 0x0200;
  if (h.compare(0, 8, kHdf5Signature) == 0 || mat73 || mat73_swapped) {
    auto f = H5File::open(path);
    if (!f) return f.error();
    FlatTable t(path, FlatFormat::kHdf5);
    t.h5_.emplace(std::move(*f));
    return t;
  }
  FlatTable t(path, mat ? FlatFormat::kMat5 : FlatFormat::kCsv);
  auto cols = mat ? readMat5(path) : readCsv(path);
  if (!cols) return cols.error();
  t.cols_ = std::move(*cols);
  return t;
}

bool FlatTable::has(const std::string& name) const {
  if (h5_) return h5_->has("/" + name);
  return cols_.count(name) != 0;
}

std::vector<std::string> FlatTable::names() const {
  std::vector<std::string> out;
  if (h5_) {
    auto l = h5_->list("/");
    if (l) out = *l;
  } else {
    for (const auto& [n, v] : cols_) out.push_back(n);
  }
  std::sort(out.begin(), out.end());
  return out;
}

Result<VecX> FlatTable::column(const std::string& name) const {
  if (h5_) {
    if (!h5_->has("/" + name)) return Error{path_ + ": no dataset '" + name + "'"};
    auto a = h5_->read("/" + name);
    if (!a) return a.error();
    std::size_t n = 1, non_unit = 0;
    for (std::size_t d : a->dims) {
      n *= d;
      if (d != 1) ++non_unit;
    }
    if (non_unit > 1 || a->dims.empty()) return Error{path_ + ": dataset '" + name + "' is not one-dimensional"};
    return VecX(Eigen::Map<const VecX>(a->data.data(), static_cast<Eigen::Index>(n)));
  }
  const auto it = cols_.find(name);
  if (it == cols_.end()) return Error{path_ + ": no " + std::string(columnWord(format_)) + " '" + name + "'"};
  return it->second;
}

Result<void> writeFlatTable(const std::string& path, FlatFormat format,
                            const std::vector<std::pair<std::string, VecX>>& columns) {
  for (const auto& c : columns)
    if (c.second.size() != columns.front().second.size())
      return Error{path + ": column '" + c.first + "' has " + std::to_string(c.second.size()) + " samples, '" +
                   columns.front().first + "' " + std::to_string(columns.front().second.size())};
  switch (format) {
    case FlatFormat::kCsv: return writeCsv(path, columns);
    case FlatFormat::kMat5: return writeMat5(path, columns);
    case FlatFormat::kHdf5: break;
  }
  auto f = H5File::open(path, H5File::Mode::kTruncate);
  if (!f) return f.error();
  for (const auto& [n, v] : columns) {
    H5Array a;
    a.dims = {static_cast<std::size_t>(v.size())};
    a.data.assign(v.data(), v.data() + v.size());
    if (auto r = f->write("/" + n, a); !r) return r;
  }
  return {};
}

}  // namespace magvis::io
