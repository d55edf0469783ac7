#include "magvis/io/h5_checked_driver.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <new>
#include <string>

namespace magvis::io::detail {

namespace {

struct CheckedFile {
  H5FD_t pub;  // first: HDF5 sees a pointer to it
  int fd = -1;
  haddr_t eoa = 0;
  haddr_t eof = 0;
  dev_t device = 0;
  ino_t inode = 0;
};

CheckedFile* self(H5FD_t* f) { return reinterpret_cast<CheckedFile*>(f); }
const CheckedFile* self(const H5FD_t* f) { return reinterpret_cast<const CheckedFile*>(f); }

// Puts `what` on HDF5's error stack (the reason H5File reports).
void fail(hid_t major, hid_t minor, const std::string& what) {
  H5Epush2(H5E_DEFAULT, __FILE__, "magvis checked read driver", __LINE__, H5E_ERR_CLS, major, minor, "%s",
           what.c_str());
}

// The largest address: that of a signed 64-bit file offset, as sec2's.
constexpr haddr_t kMaxAddress = (haddr_t{1} << 63) - 1;

H5FD_t* open(const char* name, unsigned flags, hid_t /*fapl*/, haddr_t maxaddr) {
  if ((flags & (H5F_ACC_RDWR | H5F_ACC_TRUNC | H5F_ACC_CREAT)) != 0 || maxaddr == 0 || maxaddr > kMaxAddress) {
    fail(H5E_VFL, H5E_BADVALUE, "the checked driver only reads");
    return nullptr;
  }
  const int fd = ::open(name, O_RDONLY | O_CLOEXEC);
  struct stat st {};
  if (fd < 0 || ::fstat(fd, &st) != 0) {
    const int e = errno;
    if (fd >= 0) ::close(fd);
    fail(H5E_FILE, H5E_CANTOPENFILE, std::strerror(e));
    return nullptr;
  }
  auto* f = new (std::nothrow) CheckedFile{};
  if (!f) {
    ::close(fd);
    return nullptr;
  }
  f->fd = fd;
  f->eof = static_cast<haddr_t>(st.st_size);
  f->device = st.st_dev;
  f->inode = st.st_ino;
  return &f->pub;
}

herr_t close(H5FD_t* file) {
  CheckedFile* f = self(file);
  const int r = ::close(f->fd);
  delete f;
  return r == 0 ? 0 : -1;
}

int compare(const H5FD_t* a, const H5FD_t* b) {
  const CheckedFile *x = self(a), *y = self(b);
  if (x->device != y->device) return x->device < y->device ? -1 : 1;
  if (x->inode != y->inode) return x->inode < y->inode ? -1 : 1;
  return 0;
}

// Raw-data sieving only: no metadata accumulation (see the header).
herr_t query(const H5FD_t* /*file*/, unsigned long* flags) {
  if (flags) *flags = H5FD_FEAT_DATA_SIEVE;
  return 0;
}

haddr_t getEoa(const H5FD_t* file, H5FD_mem_t /*type*/) { return self(file)->eoa; }

herr_t setEoa(H5FD_t* file, H5FD_mem_t /*type*/, haddr_t addr) {
  self(file)->eoa = addr;
  return 0;
}

haddr_t getEof(const H5FD_t* file, H5FD_mem_t /*type*/) { return self(file)->eof; }

herr_t getHandle(H5FD_t* file, hid_t /*fapl*/, void** handle) {
  if (!handle) return -1;
  *handle = &self(file)->fd;
  return 0;
}

herr_t read(H5FD_t* file, H5FD_mem_t /*type*/, hid_t /*dxpl*/, haddr_t addr, size_t size, void* buffer) {
  const CheckedFile* f = self(file);
  // An address HDF5 never gives for a sound file (the undefined address, or
  // one whose end overflows) is refused before anything is read.
  if (addr == HADDR_UNDEF || addr > kMaxAddress || size > kMaxAddress - addr) {
    fail(H5E_IO, H5E_OVERFLOW,
         "read of " + std::to_string(size) + " bytes at byte " + std::to_string(addr) +
             ": not an address in a file (of " + std::to_string(f->eof) + " bytes); a corrupt address");
    return -1;
  }
  auto* out = static_cast<unsigned char*>(buffer);
  while (size > 0) {
    const ssize_t n = ::pread(f->fd, out, size, static_cast<off_t>(addr));
    if (n < 0) {
      if (errno == EINTR) continue;
      fail(H5E_IO, H5E_READERROR, std::strerror(errno));
      return -1;
    }
    if (n == 0) {  // past the end of the file: zeros, as sec2
      std::memset(out, 0, size);
      break;
    }
    out += n;
    addr += static_cast<haddr_t>(n);
    size -= static_cast<size_t>(n);
  }
  return 0;
}

herr_t write(H5FD_t* /*file*/, H5FD_mem_t /*type*/, hid_t /*dxpl*/, haddr_t /*addr*/, size_t /*size*/,
             const void* /*buffer*/) {
  fail(H5E_IO, H5E_WRITEERROR, "the checked driver only reads");
  return -1;
}

H5FD_class_t makeClass() {
  H5FD_class_t c{};
  c.name = "magvis_checked_read";
  c.maxaddr = kMaxAddress;
  c.fc_degree = H5F_CLOSE_WEAK;
  c.open = open;
  c.close = close;
  c.cmp = compare;
  c.query = query;
  c.get_eoa = getEoa;
  c.set_eoa = setEoa;
  c.get_eof = getEof;
  c.get_handle = getHandle;
  c.read = read;
  c.write = write;
  for (auto& m : c.fl_map) m = H5FD_MEM_DEFAULT;  // one free list for every kind (as sec2)
  return c;
}

}  // namespace

hid_t checkedReadDriver() {
  static const H5FD_class_t cls = makeClass();
  static const hid_t id = H5FDregister(&cls);
  return id;
}

}  // namespace magvis::io::detail
