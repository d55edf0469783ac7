#include "magvis/io/gdal_raster.hpp"

#include <gdal_priv.h>
#include <ogr_spatialref.h>

#include <cmath>
#include <filesystem>
#include <mutex>
#include <strings.h>

#include "magvis/core/partial_file.hpp"
#include "magvis/io/h5.hpp"
#include "magvis/io/netcdf3_check.hpp"

namespace magvis::io {

namespace {

void registerOnce() {
  static std::once_flag once;
  std::call_once(once, [] { GDALAllRegister(); });
}

// Silences GDAL's stderr handler for this thread while alive and keeps the
// last message for the error text.
class QuietGdal {
 public:
  QuietGdal() {
    CPLPushErrorHandler(CPLQuietErrorHandler);
    CPLErrorReset();
  }
  ~QuietGdal() { CPLPopErrorHandler(); }
  QuietGdal(const QuietGdal&) = delete;
  QuietGdal& operator=(const QuietGdal&) = delete;
  static std::string last() {
    const char* m = CPLGetLastErrorMsg();
    return (m && *m) ? std::string(m) : std::string("no message from GDAL");
  }
};

void fillCrs(RasterInfo& info, const OGRSpatialReference& srs) {
  char* wkt = nullptr;
  const char* opts[] = {"FORMAT=WKT2_2018", nullptr};
  if (srs.exportToWkt(&wkt, opts) == OGRERR_NONE && wkt) info.crs_wkt = wkt;
  CPLFree(wkt);
  info.crs_name = srs.GetName() ? srs.GetName() : "";
  const char* auth = srs.GetAuthorityName(nullptr);
  const char* code = srs.GetAuthorityCode(nullptr);
  info.crs_authority = (auth && code) ? std::string(auth) + ":" + code : std::string();
  info.geographic = srs.IsGeographic() != 0;
  info.projected = srs.IsProjected() != 0;
  info.semi_major_m = srs.GetSemiMajor();
  info.inv_flattening = srs.GetInvFlattening();
  // WGS 84 itself (the datum), for the georeferences that need no PROJ.
  OGRSpatialReference wgs84;
  wgs84.SetWellKnownGeogCS("WGS84");
  const char* same[] = {"IGNORE_DATA_AXIS_TO_SRS_AXIS_MAPPING=YES", "CRITERION=EQUIVALENT_EXCEPT_AXIS_ORDER_GEOGCRS",
                        nullptr};
  const bool wgs84_datum = srs.IsSameGeogCS(&wgs84, same) != 0;
  info.wgs84_lonlat = info.geographic && wgs84_datum && srs.GetAxesCount() == 2 &&
                      std::abs(srs.GetAngularUnits() - 0.0174532925199433) < 1e-12 &&
                      std::abs(srs.GetPrimeMeridian()) == 0.0;
  info.utm_zone = 0;
  info.utm_north = true;
  if (info.projected && wgs84_datum && std::abs(srs.GetLinearUnits() - 1.0) < 1e-12) {
    int north = 1;
    const int zone = srs.GetUTMZone(&north);
    if (zone >= 1 && zone <= 60) {
      info.utm_zone = zone;
      info.utm_north = north != 0;
    }
  }
}

struct SrsDeleter {
  void operator()(OGRSpatialReference* p) const { p->Release(); }
};
using SrsPtr = std::unique_ptr<OGRSpatialReference, SrsDeleter>;

Result<SrsPtr> parseCrs(const std::string& crs, const std::string& where) {
  QuietGdal quiet;
  SrsPtr srs(new OGRSpatialReference());
  if (srs->SetFromUserInput(crs.c_str()) != OGRERR_NONE)
    return Error{where + ": the CRS '" + crs.substr(0, 80) + "' is not one GDAL knows (" + QuietGdal::last() + ")"};
  srs->SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  return srs;
}

}  // namespace

struct GdalRaster::Impl {
  GDALDatasetUniquePtr ds;
};

GdalRaster::GdalRaster(std::unique_ptr<Impl> impl, RasterInfo info) : impl_(std::move(impl)), info_(std::move(info)) {}
GdalRaster::GdalRaster(GdalRaster&&) noexcept = default;
GdalRaster& GdalRaster::operator=(GdalRaster&&) noexcept = default;
GdalRaster::~GdalRaster() = default;

Result<GdalRaster> GdalRaster::open(const std::string& path) {
  registerOnce();
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return Error{path + ": no such file"};
  QuietGdal quiet;
  // Text grids in double precision: GDAL reads GXF and Arc/Info ASCII grids
  // as Float32 unless told (7 digits would lose a survey's resolution).
  CPLSetThreadLocalConfigOption("GXF_DATATYPE", "Float64");
  CPLSetThreadLocalConfigOption("AAIGRID_DATATYPE", "Float64");
  // GDAL reads netCDF-4 and HDF5 rasters through HDF5 1.10, which loops
  // forever or crashes on some corrupt structures: HDF5 files are walked
  // first through magvis's checked driver. An HDF5 file is then offered to
  // GDAL's netCDF driver only (netCDF-4 grids, as GMT writes them): GDAL's
  // generic HDF5 driver crashed on a corrupt string attribute (found by
  // fuzz_map_h5), and magvis reads HDF5 maps itself. A netCDF-3 header is
  // checked for counts its bytes cannot hold: libnetcdf allocates by them
  // (netcdf3_check.hpp; found by fuzz_map_gdal).
  if (auto r = checkHdf5Structure(path); !r) return r.error();
  if (auto r = checkNetcdf3Header(path); !r) return r.error();
  const bool hdf5 = hasHdf5Signature(path);
  static const char* const kHdf5Drivers[] = {"netCDF", nullptr};
  auto impl = std::make_unique<Impl>();
  impl->ds.reset(GDALDataset::Open(path.c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY, hdf5 ? kHdf5Drivers : nullptr));
  if (!impl->ds) return Error{path + ": not a raster GDAL reads (" + QuietGdal::last() + ")"};
  GDALDataset& ds = *impl->ds;
  RasterInfo info;
  info.path = path;
  info.driver = ds.GetDriver() ? ds.GetDriver()->GetDescription() : "";
  info.width = ds.GetRasterXSize();
  info.height = ds.GetRasterYSize();
  info.has_geotransform = ds.GetGeoTransform(info.geotransform.data()) == CE_None;
  if (const OGRSpatialReference* srs = ds.GetSpatialRef()) fillCrs(info, *srs);
  for (int b = 1; b <= ds.GetRasterCount(); ++b) {
    GDALRasterBand* band = ds.GetRasterBand(b);
    RasterBand rb;
    rb.description = band->GetDescription() ? band->GetDescription() : "";
    int has = 0;
    const double nd = band->GetNoDataValue(&has);
    if (has) rb.nodata = nd;
    rb.type = GDALGetDataTypeName(band->GetRasterDataType());
    rb.color = GDALGetColorInterpretationName(band->GetColorInterpretation());
    info.bands.push_back(rb);
  }
  if (info.bands.empty()) return Error{path + ": GDAL reads it (" + info.driver + ") but it has no raster band"};
  return GdalRaster(std::move(impl), std::move(info));
}

std::string GdalRaster::metadataItem(const std::string& key, const std::string& domain) const {
  const char* v = impl_->ds->GetMetadataItem(key.c_str(), domain.empty() ? nullptr : domain.c_str());
  return v ? std::string(v) : std::string();
}

int GdalRaster::bandNamed(const std::string& name) const {
  for (std::size_t b = 0; b < info_.bands.size(); ++b)
    if (strcasecmp(info_.bands[b].description.c_str(), name.c_str()) == 0) return static_cast<int>(b) + 1;
  return 0;
}

namespace {

Result<void> checkWindow(const RasterInfo& info, int band, int x0, int y0, int w, int h) {
  if (band < 1 || band > static_cast<int>(info.bands.size()))
    return Error{info.path + ": band " + std::to_string(band) + " does not exist (the file has " +
                 std::to_string(info.bands.size()) + ")"};
  if (w <= 0 || h <= 0 || x0 < 0 || y0 < 0 || x0 + w > info.width || y0 + h > info.height)
    return Error{info.path + ": window " + std::to_string(w) + "x" + std::to_string(h) + " at (" + std::to_string(x0) +
                 ", " + std::to_string(y0) + ") is outside the " + std::to_string(info.width) + "x" +
                 std::to_string(info.height) + " raster"};
  return {};
}

}  // namespace

Result<std::vector<double>> GdalRaster::readDoubles(int band, int x0, int y0, int w, int h) const {
  if (auto r = checkWindow(info_, band, x0, y0, w, h); !r) return r.error();
  QuietGdal quiet;
  std::vector<double> out(static_cast<std::size_t>(w) * static_cast<std::size_t>(h));
  if (impl_->ds->GetRasterBand(band)->RasterIO(GF_Read, x0, y0, w, h, out.data(), w, h, GDT_Float64, 0, 0, nullptr) !=
      CE_None)
    return Error{info_.path + ": band " + std::to_string(band) + " cannot be read (" + QuietGdal::last() + ")"};
  return out;
}

Result<std::vector<std::uint8_t>> GdalRaster::readBytes(int band, int x0, int y0, int w, int h, int out_w,
                                                        int out_h) const {
  if (auto r = checkWindow(info_, band, x0, y0, w, h); !r) return r.error();
  if (out_w <= 0 || out_h <= 0) return Error{info_.path + ": output size must be positive"};
  QuietGdal quiet;
  std::vector<std::uint8_t> out(static_cast<std::size_t>(out_w) * static_cast<std::size_t>(out_h));
  GDALRasterIOExtraArg extra;
  INIT_RASTERIO_EXTRA_ARG(extra);
  extra.eResampleAlg = GRIORA_Average;
  if (impl_->ds->GetRasterBand(band)->RasterIO(GF_Read, x0, y0, w, h, out.data(), out_w, out_h, GDT_Byte, 0, 0,
                                               &extra) != CE_None)
    return Error{info_.path + ": band " + std::to_string(band) + " cannot be read (" + QuietGdal::last() + ")"};
  return out;
}

void GdalRaster::dropCache() const { impl_->ds->FlushCache(false); }

struct CrsTransform::Impl {
  std::unique_ptr<OGRCoordinateTransformation> to_ll, from_ll;
};

CrsTransform::CrsTransform(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
CrsTransform::CrsTransform(CrsTransform&&) noexcept = default;
CrsTransform& CrsTransform::operator=(CrsTransform&&) noexcept = default;
CrsTransform::~CrsTransform() = default;

Result<CrsTransform> CrsTransform::create(const std::string& crs, const std::string& where) {
  registerOnce();
  auto src = parseCrs(crs, where);
  if (!src) return src.error();
  auto wgs = parseCrs("EPSG:4326", where);
  if (!wgs) return wgs.error();
  QuietGdal quiet;
  auto impl = std::make_unique<Impl>();
  impl->to_ll.reset(OGRCreateCoordinateTransformation(src->get(), wgs->get()));
  impl->from_ll.reset(OGRCreateCoordinateTransformation(wgs->get(), src->get()));
  if (!impl->to_ll || !impl->from_ll)
    return Error{where + ": no transformation between its CRS and WGS-84 (" + QuietGdal::last() + ")"};
  return CrsTransform(std::move(impl));
}

void CrsTransform::toLonLat(std::vector<double>& x, std::vector<double>& y, std::vector<int>& ok) const {
  ok.assign(x.size(), 0);
  QuietGdal quiet;
  impl_->to_ll->Transform(static_cast<int>(x.size()), x.data(), y.data(), nullptr, ok.data());
}

void CrsTransform::fromLonLat(std::vector<double>& x, std::vector<double>& y, std::vector<int>& ok) const {
  ok.assign(x.size(), 0);
  QuietGdal quiet;
  impl_->from_ll->Transform(static_cast<int>(x.size()), x.data(), y.data(), nullptr, ok.data());
}

bool CrsTransform::toLonLat(double& x, double& y) const {
  QuietGdal quiet;
  int ok = 0;
  return impl_->to_ll->Transform(1, &x, &y, nullptr, &ok) && ok;
}

bool CrsTransform::fromLonLat(double& x, double& y) const {
  QuietGdal quiet;
  int ok = 0;
  return impl_->from_ll->Transform(1, &x, &y, nullptr, &ok) && ok;
}

Result<void> setRasterCrs(RasterInfo& info, const std::string& crs) {
  registerOnce();
  auto srs = parseCrs(crs, info.path);
  if (!srs) return srs.error();
  fillCrs(info, **srs);
  return {};
}

namespace {

// Georeference, metadata and bands into an open dataset.
Result<void> fillDataset(GDALDataset& ds, const std::string& path, int width, int height,
                         const std::array<double, 6>& geotransform, const OGRSpatialReference& srs,
                         const std::vector<GeoTiffBand>& bands,
                         const std::vector<std::pair<std::string, std::string>>& metadata) {
  double gt[6];
  for (int k = 0; k < 6; ++k) gt[k] = geotransform[static_cast<std::size_t>(k)];
  ds.SetGeoTransform(gt);
  ds.SetSpatialRef(&srs);
  for (const auto& [k, v] : metadata) ds.SetMetadataItem(k.c_str(), v.c_str());
  for (std::size_t b = 0; b < bands.size(); ++b) {
    GDALRasterBand* band = ds.GetRasterBand(static_cast<int>(b) + 1);
    band->SetDescription(bands[b].description.c_str());
    band->SetNoDataValue(std::nan(""));
    if (band->RasterIO(GF_Write, 0, 0, width, height, const_cast<double*>(bands[b].values->data()), width, height,
                       GDT_Float64, 0, 0, nullptr) != CE_None)
      return Error{path + ": band '" + bands[b].description + "' cannot be written (" + QuietGdal::last() + ")"};
  }
  return {};
}

// Closes `ds` (GDALClose flushes); an error GDAL raised on the way is the result.
Result<void> closeDataset(GDALDatasetUniquePtr& ds, const std::string& path) {
  CPLErrorReset();
  ds->FlushCache(true);
  ds.reset();
  if (CPLGetLastErrorType() == CE_Failure || CPLGetLastErrorType() == CE_Fatal)
    return Error{path + ": cannot be completed (" + QuietGdal::last() + ")"};
  return {};
}

}  // namespace

Result<void> writeRaster(const std::string& path, const std::string& driver, int width, int height,
                         const std::array<double, 6>& geotransform, const std::string& crs,
                         const std::vector<GeoTiffBand>& bands,
                         const std::vector<std::pair<std::string, std::string>>& metadata) {
  registerOnce();
  if (bands.empty()) return Error{path + ": a raster needs at least one band"};
  const auto n = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  for (const auto& b : bands)
    if (!b.values || b.values->size() != n)
      return Error{path + ": band '" + b.description + "' does not have width x height values"};
  auto srs = parseCrs(crs, path);
  if (!srs) return srs.error();
  QuietGdal quiet;
  GDALDriver* drv = GetGDALDriverManager()->GetDriverByName(driver.c_str());
  if (!drv) return Error{path + ": GDAL has no " + driver + " driver"};
  const int nb = static_cast<int>(bands.size());
  if (driver == "GTiff") {
    PartialFile partial(path);  // removed unless committed
    const char* opts[] = {"COMPRESS=DEFLATE", "PREDICTOR=3", "TILED=YES", "BIGTIFF=IF_SAFER", nullptr};
    GDALDatasetUniquePtr ds(
        drv->Create(partial.partialPath().c_str(), width, height, nb, GDT_Float64, const_cast<char**>(opts)));
    if (!ds) return Error{path + ": cannot be created (" + QuietGdal::last() + ")"};
    if (auto r = fillDataset(*ds, path, width, height, geotransform, **srs, bands, metadata); !r) return r;
    if (auto r = closeDataset(ds, path); !r) return r;
    return partial.commit();
  }
  // Other drivers through an in-memory copy (not all of them can Create).
  GDALDriver* mem = GetGDALDriverManager()->GetDriverByName("MEM");
  GDALDatasetUniquePtr src(mem->Create("", width, height, nb, GDT_Float64, nullptr));
  if (!src) return Error{path + ": no memory for the raster (" + QuietGdal::last() + ")"};
  if (auto r = fillDataset(*src, path, width, height, geotransform, **srs, bands, metadata); !r) return r;
  GDALDatasetUniquePtr ds(drv->CreateCopy(path.c_str(), src.get(), FALSE, nullptr, nullptr, nullptr));
  if (!ds) return Error{path + ": cannot be written as " + driver + " (" + QuietGdal::last() + ")"};
  return closeDataset(ds, path);
}

namespace {

template <class T>
Result<void> writeImage(const std::string& path, int width, int height, const std::vector<std::vector<T>>& bands,
                        const std::optional<std::array<double, 6>>& geotransform, const std::string& crs,
                        std::optional<double> nodata, GDALDataType type) {
  registerOnce();
  const int nb = static_cast<int>(bands.size());
  if (nb < 1 || nb > 4) return Error{path + ": an image has 1 to 4 bands, not " + std::to_string(nb)};
  const auto n = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  if (width <= 0 || height <= 0) return Error{path + ": the image size must be positive"};
  for (const auto& b : bands)
    if (b.size() != n) return Error{path + ": a band does not have width x height values"};
  SrsPtr srs;
  if (!crs.empty()) {
    auto s = parseCrs(crs, path);
    if (!s) return s.error();
    srs = std::move(*s);
  }
  QuietGdal quiet;
  GDALDriver* drv = GetGDALDriverManager()->GetDriverByName("GTiff");
  if (!drv) return Error{path + ": GDAL has no GTiff driver"};
  std::vector<const char*> opts = {"COMPRESS=DEFLATE", "PREDICTOR=2", "TILED=YES", "BIGTIFF=IF_SAFER"};
  if (nb >= 3) opts.push_back("PHOTOMETRIC=RGB");
  if (nb == 2 || nb == 4) opts.push_back("ALPHA=YES");
  opts.push_back(nullptr);
  PartialFile partial(path);  // removed unless committed
  GDALDatasetUniquePtr ds(
      drv->Create(partial.partialPath().c_str(), width, height, nb, type, const_cast<char**>(opts.data())));
  if (!ds) return Error{path + ": cannot be created (" + QuietGdal::last() + ")"};
  if (geotransform) {
    double gt[6];
    for (int k = 0; k < 6; ++k) gt[k] = (*geotransform)[static_cast<std::size_t>(k)];
    ds->SetGeoTransform(gt);
  }
  if (srs) ds->SetSpatialRef(srs.get());
  for (int b = 0; b < nb; ++b) {
    GDALRasterBand* band = ds->GetRasterBand(b + 1);
    if (nodata) band->SetNoDataValue(*nodata);
    if (band->RasterIO(GF_Write, 0, 0, width, height, const_cast<T*>(bands[static_cast<std::size_t>(b)].data()), width,
                       height, type, 0, 0, nullptr) != CE_None)
      return Error{path + ": band " + std::to_string(b + 1) + " cannot be written (" + QuietGdal::last() + ")"};
  }
  if (auto r = closeDataset(ds, path); !r) return r;
  return partial.commit();
}

}  // namespace

Result<void> writeImageTiff(const std::string& path, int width, int height,
                            const std::vector<std::vector<std::uint8_t>>& bands,
                            const std::optional<std::array<double, 6>>& geotransform, const std::string& crs,
                            std::optional<double> nodata) {
  return writeImage(path, width, height, bands, geotransform, crs, nodata, GDT_Byte);
}

Result<void> writeImageTiff(const std::string& path, int width, int height,
                            const std::vector<std::vector<std::uint16_t>>& bands,
                            const std::optional<std::array<double, 6>>& geotransform, const std::string& crs,
                            std::optional<double> nodata) {
  return writeImage(path, width, height, bands, geotransform, crs, nodata, GDT_UInt16);
}

std::int64_t gdalCacheBytes() { return GDALGetCacheUsed64(); }

std::string gdalVersion() { return GDALVersionInfo("RELEASE_NAME"); }

}  // namespace magvis::io
