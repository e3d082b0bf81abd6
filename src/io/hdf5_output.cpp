#include "io/hdf5_output.hpp"

#include <fcntl.h>
#include <hdf5.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <numeric>
#include <sstream>

#ifndef H5_HAVE_PARALLEL
#error \
    "SeedDEM writes results with MPI-IO: build against the parallel HDF5 (libhdf5-openmpi-dev, pkg-config hdf5-openmpi), not the serial one"
#endif

namespace seeddem {

namespace fs = std::filesystem;

namespace {

// ---- error handling ----------------------------------------------------------

// The HDF5 error stack as one line (innermost cause last), then cleared.
// MPI-IO failures carry the MPI error string, e.g. "No space left on device".
std::string h5_error_text() {
  std::string text;
  H5Ewalk2(
      H5E_DEFAULT, H5E_WALK_UPWARD,
      [](unsigned, const H5E_error2_t* e, void* data) -> herr_t {
        auto* s = static_cast<std::string*>(data);
        if (e->desc && *e->desc) {
          if (!s->empty()) *s += "; ";
          *s += e->desc;
        }
        return 0;
      },
      &text);
  H5Eclear2(H5E_DEFAULT);
  return text;
}

[[noreturn]] void h5_fail(const std::string& what) {
  const int err = errno;  // the system call under a failed write, if any
  std::string why = h5_error_text();
  // HDF5's stack says only "file write failed"; the cause a user can act
  // on is the system's (MPI-IO prints it on its own line, if at all).
  if (err == ENOSPC || err == EROFS || err == EDQUOT || err == EIO || err == EFBIG)
    why += std::string(why.empty() ? "" : "; ") + std::strerror(err);
  throw OutputError(what + (why.empty() ? "" : ": " + why));
}

hid_t ck_id(hid_t id, const std::string& what) {
  if (id < 0) h5_fail(what);
  return id;
}
void ck(herr_t status, const std::string& what) {
  if (status < 0) h5_fail(what);
}

// Owns one HDF5 identifier and closes it with the matching H5?close.
class H5Handle {
 public:
  H5Handle() = default;
  H5Handle(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  H5Handle(const H5Handle&) = delete;
  H5Handle& operator=(const H5Handle&) = delete;
  H5Handle(H5Handle&& o) noexcept
      : id_(o.id_), close_(o.close_), parallel_write_(o.parallel_write_) {
    o.id_ = -1;
  }
  H5Handle& operator=(H5Handle&& o) noexcept {
    std::swap(id_, o.id_);
    std::swap(close_, o.close_);
    std::swap(parallel_write_, o.parallel_write_);
    return *this;
  }
  // A file open for writing on all ranks is not closed while an exception
  // unwinds: H5Fclose is collective, and when one rank's write failed
  // (ENOSPC, EROFS) the others are still inside a collective write, so the
  // close deadlocked the job before the catch could MPI_Abort it (found by
  // tests/e2e/output_faults_preload.sh, issue 23). The handle is left to
  // the abort; the file is the .tmp of a checkpoint or results.h5 under its
  // .writing marker, both treated as incomplete.
  ~H5Handle() {
    if (id_ >= 0 && !(parallel_write_ && std::uncaught_exceptions() > 0)) close_(id_);
  }
  H5Handle&& for_parallel_write() && {
    parallel_write_ = true;
    return std::move(*this);
  }
  hid_t get() const { return id_; }
  operator hid_t() const { return id_; }
  // Closes now and checks (H5Fclose is where buffered data reach the disk).
  void close(const std::string& what) {
    const hid_t id = id_;
    id_ = -1;
    ck(close_(id), what);
  }

 private:
  hid_t id_ = -1;
  herr_t (*close_)(hid_t) = nullptr;
  bool parallel_write_ = false;
};

H5Handle plist(hid_t cls) { return {ck_id(H5Pcreate(cls), "H5Pcreate"), H5Pclose}; }

H5Handle mpio_fapl(MPI_Comm comm) {
  H5Handle fapl = plist(H5P_FILE_ACCESS);
  ck(H5Pset_fapl_mpio(fapl, comm, MPI_INFO_NULL), "H5Pset_fapl_mpio");
  // 1.8 format: dense attribute storage, so the embedded scene text may
  // exceed the 64 KiB object-header limit.
  ck(H5Pset_libver_bounds(fapl, H5F_LIBVER_V18, H5F_LIBVER_LATEST), "H5Pset_libver_bounds");
  return fapl;
}

H5Handle create_file(MPI_Comm comm, const std::string& path) {
  H5Handle fcpl = plist(H5P_FILE_CREATE);
  ck(H5Pset_attr_phase_change(fcpl, 0, 0), "H5Pset_attr_phase_change");
  H5Handle fapl = mpio_fapl(comm);
  return H5Handle(
             ck_id(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, fcpl, fapl), "cannot create " + path),
             H5Fclose)
      .for_parallel_write();
}

H5Handle open_file(MPI_Comm comm, const std::string& path, unsigned flags) {
  H5Handle fapl = mpio_fapl(comm);
  H5Handle f(ck_id(H5Fopen(path.c_str(), flags, fapl), "cannot open " + path), H5Fclose);
  if (flags & H5F_ACC_RDWR) return std::move(f).for_parallel_write();
  return f;
}

H5Handle collective_dxpl() {
  H5Handle dxpl = plist(H5P_DATASET_XFER);
  // Collective transfer: required for compressed (filtered) datasets in
  // parallel HDF5 1.10, and lets MPI-IO aggregate the ranks' blocks.
  ck(H5Pset_dxpl_mpio(dxpl, H5FD_MPIO_COLLECTIVE), "H5Pset_dxpl_mpio");
  return dxpl;
}

H5Handle create_group(hid_t loc, const std::string& name) {
  return {ck_id(H5Gcreate2(loc, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                "cannot create group " + name),
          H5Gclose};
}
H5Handle open_group(hid_t loc, const std::string& name) {
  return {ck_id(H5Gopen2(loc, name.c_str(), H5P_DEFAULT), "cannot open group " + name), H5Gclose};
}
H5Handle open_or_create_group(hid_t loc, const std::string& name) {
  const htri_t exists = H5Lexists(loc, name.c_str(), H5P_DEFAULT);
  ck(exists, "H5Lexists " + name);
  return exists > 0 ? open_group(loc, name) : create_group(loc, name);
}
bool has_link(hid_t loc, const std::string& name) {
  const htri_t exists = H5Lexists(loc, name.c_str(), H5P_DEFAULT);
  ck(exists, "H5Lexists " + name);
  return exists > 0;
}

// ---- attributes (metadata: every rank writes the same value) ----------------

void write_attr_raw(hid_t loc, const char* name, hid_t type, const void* value) {
  if (H5Aexists(loc, name) > 0) ck(H5Adelete(loc, name), std::string("H5Adelete ") + name);
  H5Handle space{ck_id(H5Screate(H5S_SCALAR), "H5Screate"), H5Sclose};
  H5Handle attr{ck_id(H5Acreate2(loc, name, type, space, H5P_DEFAULT, H5P_DEFAULT),
                      std::string("cannot create attribute ") + name),
                H5Aclose};
  ck(H5Awrite(attr, type, value), std::string("cannot write attribute ") + name);
}
void write_attr(hid_t loc, const char* name, double v) {
  write_attr_raw(loc, name, H5T_NATIVE_DOUBLE, &v);
}
void write_attr(hid_t loc, const char* name, long long v) {
  write_attr_raw(loc, name, H5T_NATIVE_LLONG, &v);
}
void write_attr(hid_t loc, const char* name, const std::vector<double>& v) {
  if (H5Aexists(loc, name) > 0) ck(H5Adelete(loc, name), std::string("H5Adelete ") + name);
  const hsize_t n = v.size();
  H5Handle space{ck_id(H5Screate_simple(1, &n, nullptr), "H5Screate_simple"), H5Sclose};
  H5Handle attr{ck_id(H5Acreate2(loc, name, H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT),
                      std::string("cannot create attribute ") + name),
                H5Aclose};
  ck(H5Awrite(attr, H5T_NATIVE_DOUBLE, v.data()), std::string("cannot write attribute ") + name);
}
std::vector<double> read_attr_doubles(hid_t loc, const char* name, std::size_t n) {
  H5Handle attr{ck_id(H5Aopen(loc, name, H5P_DEFAULT), std::string("no attribute ") + name),
                H5Aclose};
  H5Handle space{ck_id(H5Aget_space(attr), "H5Aget_space"), H5Sclose};
  if (H5Sget_simple_extent_npoints(space) != static_cast<hssize_t>(n))
    throw OutputError(std::string("attribute ") + name + " has not " + std::to_string(n) +
                      " values");
  std::vector<double> v(n);
  ck(H5Aread(attr, H5T_NATIVE_DOUBLE, v.data()), std::string("cannot read attribute ") + name);
  return v;
}
void write_attr(hid_t loc, const char* name, const std::string& v) {
  // Fixed-length string (variable-length data are not writable in parallel).
  H5Handle type{ck_id(H5Tcopy(H5T_C_S1), "H5Tcopy"), H5Tclose};
  ck(H5Tset_size(type, std::max<std::size_t>(1, v.size())), "H5Tset_size");
  ck(H5Tset_cset(type, H5T_CSET_UTF8), "H5Tset_cset");
  const std::string padded = v.empty() ? std::string(1, '\0') : v;
  write_attr_raw(loc, name, type, padded.data());
}

double read_attr_double(hid_t loc, const char* name) {
  H5Handle attr{ck_id(H5Aopen(loc, name, H5P_DEFAULT), std::string("no attribute ") + name),
                H5Aclose};
  double v = 0;
  ck(H5Aread(attr, H5T_NATIVE_DOUBLE, &v), std::string("cannot read attribute ") + name);
  return v;
}
long long read_attr_ll(hid_t loc, const char* name) {
  H5Handle attr{ck_id(H5Aopen(loc, name, H5P_DEFAULT), std::string("no attribute ") + name),
                H5Aclose};
  long long v = 0;
  ck(H5Aread(attr, H5T_NATIVE_LLONG, &v), std::string("cannot read attribute ") + name);
  return v;
}
std::string read_attr_string(hid_t loc, const char* name) {
  H5Handle attr{ck_id(H5Aopen(loc, name, H5P_DEFAULT), std::string("no attribute ") + name),
                H5Aclose};
  H5Handle type{ck_id(H5Aget_type(attr), "H5Aget_type"), H5Tclose};
  if (H5Tis_variable_str(type) > 0) {  // e.g. written by h5py
    H5Handle mem{ck_id(H5Tcopy(H5T_C_S1), "H5Tcopy"), H5Tclose};
    ck(H5Tset_size(mem, H5T_VARIABLE), "H5Tset_size");
    ck(H5Tset_cset(mem, H5Tget_cset(type)), "H5Tset_cset");  // h5py writes UTF-8
    char* s = nullptr;
    ck(H5Aread(attr, mem, &s), std::string("cannot read attribute ") + name);
    std::string v = s ? s : "";
    H5free_memory(s);
    return v;
  }
  const std::size_t size = H5Tget_size(type);
  if (size == 0) h5_fail(std::string("H5Tget_size ") + name);
  std::string v(size, '\0');
  ck(H5Aread(attr, type, v.data()), std::string("cannot read attribute ") + name);
  v.resize(std::strlen(v.c_str()));
  return v;
}

std::vector<std::string> split_lines(const std::string& s) {
  std::vector<std::string> out;
  std::istringstream in(s);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}
std::string join_lines(const std::vector<std::string>& v) {
  std::string s;
  for (const std::string& x : v) s += x + "\n";
  return s;
}

// ---- datasets ----------------------------------------------------------------

// Creates dataset `name` of `total_rows` x `width` (1-D when width == 1) and
// writes this rank's `my_rows` rows at row `offset`, collectively. Chunked
// and deflated when `compression` > 0 (and there is something to chunk).
void write_rows(hid_t loc, const std::string& name, hid_t mem_type, hid_t file_type,
                const void* data, hsize_t total_rows, hsize_t offset, hsize_t my_rows, int width,
                int compression, const char* unit, double* bytes) {
  const int rank = width == 1 ? 1 : 2;
  const hsize_t dims[2] = {total_rows, static_cast<hsize_t>(width)};
  H5Handle fspace{ck_id(H5Screate_simple(rank, dims, nullptr), "H5Screate_simple"), H5Sclose};
  H5Handle dcpl = plist(H5P_DATASET_CREATE);
  ck(H5Pset_fill_time(dcpl, H5D_FILL_TIME_NEVER), "H5Pset_fill_time");
  if (compression > 0 && total_rows > 0) {
    // ~256 KiB chunks: large enough for deflate to pay, small enough that
    // a rank's block spans few chunks shared with its neighbours.
    const hsize_t chunk_rows =
        std::min<hsize_t>(total_rows, std::max<hsize_t>(1, 32768 / static_cast<hsize_t>(width)));
    const hsize_t chunk[2] = {chunk_rows, static_cast<hsize_t>(width)};
    ck(H5Pset_chunk(dcpl, rank, chunk), "H5Pset_chunk");
    ck(H5Pset_shuffle(dcpl), "H5Pset_shuffle");
    ck(H5Pset_deflate(dcpl, static_cast<unsigned>(compression)), "H5Pset_deflate");
  }
  H5Handle dset{
      ck_id(H5Dcreate2(loc, name.c_str(), file_type, fspace, H5P_DEFAULT, dcpl, H5P_DEFAULT),
            "cannot create dataset " + name),
      H5Dclose};
  if (unit) write_attr(dset, "unit", std::string(unit));
  // An empty dataset has no storage to write to (every rank knows the total).
  if (total_rows == 0) return;
  const hsize_t start[2] = {offset, 0}, count[2] = {my_rows, static_cast<hsize_t>(width)};
  const hsize_t mdims[2] = {std::max<hsize_t>(my_rows, 1), static_cast<hsize_t>(width)};
  H5Handle mspace{ck_id(H5Screate_simple(rank, mdims, nullptr), "H5Screate_simple"), H5Sclose};
  if (my_rows > 0) {
    ck(H5Sselect_hyperslab(fspace, H5S_SELECT_SET, start, nullptr, count, nullptr),
       "H5Sselect_hyperslab");
  } else {
    ck(H5Sselect_none(fspace), "H5Sselect_none");
    ck(H5Sselect_none(mspace), "H5Sselect_none");
  }
  H5Handle dxpl = collective_dxpl();
  ck(H5Dwrite(dset, mem_type, mspace, fspace, dxpl, data), "cannot write dataset " + name);
  if (bytes) *bytes += static_cast<double>(my_rows) * width * H5Tget_size(mem_type);
}

// Reads rows [offset, offset + n) of a 1-D or 2-D dataset into `out`.
template <class T>
void read_rows(hid_t loc, const std::string& name, hid_t mem_type, hsize_t offset, hsize_t n,
               std::vector<T>& out, int* width_out = nullptr, hsize_t* total_out = nullptr) {
  H5Handle dset{ck_id(H5Dopen2(loc, name.c_str(), H5P_DEFAULT), "no dataset " + name), H5Dclose};
  H5Handle fspace{ck_id(H5Dget_space(dset), "H5Dget_space"), H5Sclose};
  hsize_t dims[2] = {0, 1};
  const int rank = H5Sget_simple_extent_ndims(fspace);
  if (rank < 1 || rank > 2) h5_fail("dataset " + name + " is not 1-D or 2-D");
  ck(H5Sget_simple_extent_dims(fspace, dims, nullptr), "H5Sget_simple_extent_dims");
  const int width = rank == 2 ? static_cast<int>(dims[1]) : 1;
  if (width_out) *width_out = width;
  if (total_out) *total_out = dims[0];
  if (n == static_cast<hsize_t>(-1)) n = dims[0] - std::min(offset, dims[0]);
  if (offset + n > dims[0]) throw OutputError("dataset " + name + " has too few rows");
  out.resize(n * width);
  const hsize_t start[2] = {offset, 0}, count[2] = {n, static_cast<hsize_t>(width)};
  const hsize_t mdims[2] = {std::max<hsize_t>(n, 1), static_cast<hsize_t>(width)};
  H5Handle mspace{ck_id(H5Screate_simple(rank, mdims, nullptr), "H5Screate_simple"), H5Sclose};
  if (n > 0) {
    ck(H5Sselect_hyperslab(fspace, H5S_SELECT_SET, start, nullptr, count, nullptr),
       "H5Sselect_hyperslab");
  } else {
    ck(H5Sselect_none(fspace), "H5Sselect_none");
    ck(H5Sselect_none(mspace), "H5Sselect_none");
  }
  // Independent reads: a rank with nothing to read may skip the call.
  if (n > 0)
    ck(H5Dread(dset, mem_type, mspace, fspace, H5P_DEFAULT, out.data()),
       "cannot read dataset " + name);
}

hsize_t dataset_rows(hid_t loc, const std::string& name) {
  H5Handle dset{ck_id(H5Dopen2(loc, name.c_str(), H5P_DEFAULT), "no dataset " + name), H5Dclose};
  H5Handle fspace{ck_id(H5Dget_space(dset), "H5Dget_space"), H5Sclose};
  hsize_t dims[2] = {0, 0};
  ck(H5Sget_simple_extent_dims(fspace, dims, nullptr), "H5Sget_simple_extent_dims");
  return dims[0];
}

// ---- time series (rank 0's data, metadata agreed by broadcast) ---------------

// Rank 0's table layout, broadcast so that every rank makes the same
// metadata calls: "table\tcolumn\tunit\twidth\trows" per column.
struct ColumnMeta {
  std::string table, column, unit;
  int width;
  hsize_t rows;
};

std::vector<ColumnMeta> agree_layout(MPI_Comm comm, const std::vector<SeriesTable>& tables) {
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  std::string text;
  if (rank == 0) {
    std::ostringstream o;
    for (const SeriesTable& t : tables)
      for (const SeriesColumn& c : t.columns)
        o << t.name << '\t' << c.name << '\t' << c.unit << '\t' << c.width << '\t' << c.rows()
          << '\n';
    text = o.str();
  }
  long long len = static_cast<long long>(text.size());
  MPI_Bcast(&len, 1, MPI_LONG_LONG, 0, comm);
  text.resize(static_cast<std::size_t>(len));
  MPI_Bcast(text.data(), static_cast<int>(len), MPI_CHAR, 0, comm);
  std::vector<ColumnMeta> meta;
  for (const std::string& line : split_lines(text)) {
    std::istringstream in(line);
    ColumnMeta m;
    std::string width, rows;
    std::getline(in, m.table, '\t');
    std::getline(in, m.column, '\t');
    std::getline(in, m.unit, '\t');
    std::getline(in, width, '\t');
    std::getline(in, rows, '\t');
    m.width = std::stoi(width);
    m.rows = std::stoull(rows);
    meta.push_back(m);
  }
  return meta;
}

const SeriesColumn* find_column(const std::vector<SeriesTable>& tables, const ColumnMeta& m) {
  for (const SeriesTable& t : tables)
    if (t.name == m.table)
      for (const SeriesColumn& c : t.columns)
        if (c.name == m.column) return &c;
  return nullptr;
}

// Writes every column under group `root`/<table>/<column> as an extendible
// dataset, appending rows [written, rows). `written` is keyed
// "table/column"; columns not in it are (re)written from row 0.
void write_tables(MPI_Comm comm, hid_t root, const std::vector<SeriesTable>& tables,
                  std::map<std::string, std::size_t>& written, double* bytes) {
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  const std::vector<ColumnMeta> meta = agree_layout(comm, tables);
  std::map<std::string, std::vector<std::string>> order;  // table -> columns in order
  for (const ColumnMeta& m : meta) order[m.table].push_back(m.column);
  H5Handle dxpl = collective_dxpl();
  for (const auto& [table, columns] : order) {
    H5Handle group = open_or_create_group(root, table);
    // Column order for readers (HDF5 lists links by name).
    write_attr(group, "columns", join_lines(columns));
  }
  for (const ColumnMeta& m : meta) {
    H5Handle group = open_group(root, m.table);
    const std::string key = m.table + "/" + m.column;
    const int drank = m.width == 1 ? 1 : 2;
    const hsize_t w = static_cast<hsize_t>(m.width);
    H5Handle dset;
    const bool exists = has_link(group, m.column);
    if (!exists) {
      const hsize_t dims[2] = {m.rows, w}, maxdims[2] = {H5S_UNLIMITED, w};
      H5Handle space{ck_id(H5Screate_simple(drank, dims, maxdims), "H5Screate_simple"), H5Sclose};
      H5Handle dcpl = plist(H5P_DATASET_CREATE);
      const hsize_t chunk[2] = {std::max<hsize_t>(1, 4096 / w), w};
      ck(H5Pset_chunk(dcpl, drank, chunk), "H5Pset_chunk");
      dset = H5Handle{ck_id(H5Dcreate2(group, m.column.c_str(), H5T_NATIVE_DOUBLE, space,
                                       H5P_DEFAULT, dcpl, H5P_DEFAULT),
                            "cannot create dataset " + key),
                      H5Dclose};
      write_attr(dset, "unit", m.unit);
      written[key] = 0;
    } else {
      dset = H5Handle{ck_id(H5Dopen2(group, m.column.c_str(), H5P_DEFAULT), "no dataset " + key),
                      H5Dclose};
      const hsize_t dims[2] = {m.rows, w};
      ck(H5Dset_extent(dset, dims), "cannot extend " + key);
      if (!written.count(key)) written[key] = 0;
    }
    const hsize_t from = std::min<hsize_t>(written[key], m.rows);
    const hsize_t n = m.rows - from;
    written[key] = m.rows;
    if (n == 0) continue;  // the same on every rank (rank 0's layout)
    H5Handle fspace{ck_id(H5Dget_space(dset), "H5Dget_space"), H5Sclose};
    const hsize_t mdims[2] = {std::max<hsize_t>(n, 1), w};
    H5Handle mspace{ck_id(H5Screate_simple(drank, mdims, nullptr), "H5Screate_simple"), H5Sclose};
    const SeriesColumn* col = rank == 0 ? find_column(tables, m) : nullptr;
    if (rank == 0 && n > 0) {
      const hsize_t start[2] = {from, 0}, count[2] = {n, w};
      ck(H5Sselect_hyperslab(fspace, H5S_SELECT_SET, start, nullptr, count, nullptr),
         "H5Sselect_hyperslab");
    } else {
      ck(H5Sselect_none(fspace), "H5Sselect_none");
      ck(H5Sselect_none(mspace), "H5Sselect_none");
    }
    const double dummy = 0;
    const double* data = (rank == 0 && n > 0) ? col->values.data() + from * w : &dummy;
    ck(H5Dwrite(dset, H5T_NATIVE_DOUBLE, mspace, fspace, dxpl, data), "cannot write " + key);
    if (rank == 0 && bytes) *bytes += static_cast<double>(n * w * sizeof(double));
  }
}

std::vector<SeriesTable> read_tables(hid_t root) {
  std::vector<std::string> names;
  H5Literate(
      root, H5_INDEX_NAME, H5_ITER_INC, nullptr,
      [](hid_t, const char* name, const H5L_info_t*, void* data) -> herr_t {
        static_cast<std::vector<std::string>*>(data)->push_back(name);
        return 0;
      },
      &names);
  std::vector<SeriesTable> tables;
  for (const std::string& t : names) {
    H5Handle group = open_group(root, t);
    SeriesTable table;
    table.name = t;
    for (const std::string& c : split_lines(read_attr_string(group, "columns"))) {
      SeriesColumn col;
      col.name = c;
      read_rows(group.get(), c, H5T_NATIVE_DOUBLE, 0, static_cast<hsize_t>(-1), col.values,
                &col.width);
      H5Handle dset{ck_id(H5Dopen2(group, c.c_str(), H5P_DEFAULT), "no dataset " + c), H5Dclose};
      col.unit = read_attr_string(dset, "unit");
      table.columns.push_back(std::move(col));
    }
    tables.push_back(std::move(table));
  }
  return tables;
}

SeriesTable state_table(const std::string& name,
                        const std::map<std::string, std::vector<double>>& state) {
  SeriesTable t;
  t.name = name;
  for (const auto& [k, v] : state) t.columns.push_back({k, "", 1, v});
  return t;
}

void write_run_attrs(hid_t file, const RunInfo& info) {
  write_attr(file, "scene_name", info.scene_name);
  write_attr(file, "scene_type", info.scene_type);
  write_attr(file, "input_file", info.input_file);
  write_attr(file, "input_scene", info.input_text);
  write_attr(file, "input_overrides", join_lines(info.overrides));
  write_attr(file, "code_version", info.code_version);
  write_attr(file, "git", info.git);
  write_attr(file, "ranks", static_cast<long long>(info.ranks));
  write_attr(file, "dt", info.dt);
  write_attr(file, "units", std::string("SI: m, kg, s, N, N m, rad, rad/s"));
  write_attr(file, "wall_names", join_lines(info.wall_names));
  write_attr(file, "region_names", join_lines(info.region_names));
}

// /shapes: the scene's shape table (docs/output.md), written by rank 0's
// rows inside collective calls. Sub-spheres of all shapes back to back;
// shape s owns rows [sphere_start[s], sphere_start[s + 1]).
void write_shape_table(MPI_Comm comm, hid_t loc, const ShapeTable& table, double* bytes) {
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  H5Handle g = create_group(loc, "shapes");
  std::vector<std::string> names, kinds;
  const hsize_t ns = table.shapes.size();
  std::vector<double> axes, bound, volume, offset, radius;
  std::vector<std::int64_t> start{0};
  for (const Shape& sh : table.shapes) {
    names.push_back(sh.name);
    kinds.push_back(sh.kind == ShapeKind::multisphere ? "multisphere" : "ellipsoid");
    for (int c = 0; c < 3; ++c) axes.push_back(sh.axes[c]);
    bound.push_back(sh.bounding_radius);
    volume.push_back(sh.volume);
    for (const SubSphere& ss : sh.spheres) {
      for (int c = 0; c < 3; ++c) offset.push_back(ss.offset[c]);
      radius.push_back(ss.radius);
    }
    start.push_back(static_cast<std::int64_t>(radius.size()));
  }
  const hsize_t np = radius.size();
  write_attr(g, "names", join_lines(names));
  write_attr(g, "kinds", join_lines(kinds));
  write_attr(g, "frame",
             std::string("body frame = principal axes: semi_axes along body x, y, z; a "
                         "particle's orientation q rotates body to world (x_world = x + R(q) "
                         "sphere_offset)"));
  const hsize_t me_s = rank == 0 ? ns : 0, me_s1 = rank == 0 ? ns + 1 : 0,
                me_p = rank == 0 ? np : 0;
  write_rows(g, "semi_axes", H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, axes.data(), ns, 0, me_s, 3, 0, "m",
             bytes);
  write_rows(g, "bounding_radius", H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, bound.data(), ns, 0, me_s, 1,
             0, "m", bytes);
  write_rows(g, "volume", H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, volume.data(), ns, 0, me_s, 1, 0,
             "m^3", bytes);
  write_rows(g, "sphere_start", H5T_NATIVE_INT64, H5T_STD_I64LE, start.data(), ns + 1, 0, me_s1, 1,
             0, "-", bytes);
  write_rows(g, "sphere_offset", H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, offset.data(), np, 0, me_p, 3,
             0, "m", bytes);
  write_rows(g, "sphere_radius", H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, radius.data(), np, 0, me_p, 1,
             0, "m", bytes);
}

ShapeTable read_shape_table(hid_t loc) {
  ShapeTable table;
  if (!has_link(loc, "shapes")) return table;
  H5Handle g = open_group(loc, "shapes");
  const std::vector<std::string> names = split_lines(read_attr_string(g, "names"));
  const std::vector<std::string> kinds = split_lines(read_attr_string(g, "kinds"));
  std::vector<double> axes, bound, volume, offset, radius;
  std::vector<std::int64_t> start;
  const hsize_t all = static_cast<hsize_t>(-1);
  read_rows(g.get(), "semi_axes", H5T_NATIVE_DOUBLE, 0, all, axes);
  read_rows(g.get(), "bounding_radius", H5T_NATIVE_DOUBLE, 0, all, bound);
  read_rows(g.get(), "volume", H5T_NATIVE_DOUBLE, 0, all, volume);
  read_rows(g.get(), "sphere_start", H5T_NATIVE_INT64, 0, all, start);
  read_rows(g.get(), "sphere_offset", H5T_NATIVE_DOUBLE, 0, all, offset);
  read_rows(g.get(), "sphere_radius", H5T_NATIVE_DOUBLE, 0, all, radius);
  const std::size_t ns = bound.size();
  if (names.size() != ns || kinds.size() != ns || axes.size() != 3 * ns || start.size() != ns + 1 ||
      static_cast<std::size_t>(start[ns]) != radius.size() || offset.size() != 3 * radius.size())
    throw OutputError("/shapes: inconsistent shape table");
  for (std::size_t s = 0; s < ns; ++s) {
    Shape sh;
    sh.name = names[s];
    sh.kind = kinds[s] == "ellipsoid" ? ShapeKind::ellipsoid : ShapeKind::multisphere;
    sh.axes = Vec3(axes[3 * s], axes[3 * s + 1], axes[3 * s + 2]);
    sh.bounding_radius = bound[s];
    sh.volume = volume[s];
    for (std::int64_t k = start[s]; k < start[s + 1]; ++k)
      sh.spheres.push_back({Vec3(offset[3 * k], offset[3 * k + 1], offset[3 * k + 2]), radius[k]});
    table.shapes.push_back(std::move(sh));
  }
  return table;
}

// Differences between the checkpoint's shape table and the input's ("" if
// none): a restarted clump run must see the clumps it was written with.
std::string shape_table_difference(const ShapeTable& ck, const ShapeTable& in) {
  std::ostringstream o;
  o.precision(10);
  if (ck.shapes.size() != in.shapes.size()) {
    o << ck.shapes.size() << " particle shapes in the checkpoint, " << in.shapes.size()
      << " in the input";
    return o.str();
  }
  auto close = [](double a, double b) { return std::abs(a - b) <= 1e-12 * std::abs(b) + 1e-18; };
  for (std::size_t s = 0; s < ck.shapes.size(); ++s) {
    const Shape &a = ck.shapes[s], &b = in.shapes[s];
    std::ostringstream m;
    m.precision(10);
    if (a.kind != b.kind) m << " kind differs";
    if (!(close(a.axes[0], b.axes[0]) && close(a.axes[1], b.axes[1]) &&
          close(a.axes[2], b.axes[2])))
      m << " semi_axes (" << a.axes.transpose() << ") vs (" << b.axes.transpose() << ")";
    if (a.spheres.size() != b.spheres.size()) {
      m << " spheres " << a.spheres.size() << " vs " << b.spheres.size();
    } else {
      for (std::size_t k = 0; k < a.spheres.size(); ++k)
        if (!close(a.spheres[k].radius, b.spheres[k].radius) ||
            (a.spheres[k].offset - b.spheres[k].offset).norm() > 1e-12 * b.bounding_radius) {
          m << " sub-sphere " << k << " differs";
          break;
        }
    }
    if (m.tellp() > 0) {
      if (o.tellp() > 0) o << "; ";
      o << "shape " << s << ":" << m.str() << " (checkpoint vs input)";
    }
  }
  return o.str();
}

std::string step_name(long long step) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "step_%010lld", step);
  return buf;
}

// fsync a file or folder (so a rename after it never exposes missing data).
void fsync_path(const std::string& path, bool directory) {
  const int fd = ::open(path.c_str(), directory ? O_RDONLY | O_DIRECTORY : O_RDONLY);
  if (fd < 0) throw OutputError("cannot open " + path + ": " + std::strerror(errno));
  const int r = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  if (r != 0) throw OutputError("fsync " + path + ": " + std::strerror(err));
}

// Runs `f` on rank 0 only and turns its failure into the same OutputError
// on every rank (so no rank waits in a collective the others left).
template <class F>
void on_rank0(MPI_Comm comm, F&& f) {
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  std::string error;
  if (rank == 0) {
    try {
      f();
    } catch (const std::exception& e) {
      error = *e.what() ? e.what() : "unknown error";
    }
  }
  throw_if_any_failed(comm, error);
}

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

}  // namespace

// ==== results.h5 ===============================================================

// results.h5.writing exists on disk exactly while some rank may be changing
// results.h5: rank 0 creates it before the collective open, everyone waits,
// and it is removed once every rank has closed the file. A write that throws
// leaves it (the file may be half written, and the other ranks may be inside
// a collective call, so no barrier then).
ResultsFile::WriteMarker::WriteMarker(const ResultsFile& f)
    : file_(f), exceptions_(std::uncaught_exceptions()) {
  if (file_.rank_ == 0) {
    std::FILE* m = std::fopen(file_.marker_path().c_str(), "w");
    if (!m) throw OutputError("cannot create " + file_.marker_path() + ": " + std::strerror(errno));
    std::fclose(m);
  }
  MPI_Barrier(file_.comm_);
}

ResultsFile::WriteMarker::~WriteMarker() {
  if (std::uncaught_exceptions() > exceptions_) return;
  MPI_Barrier(file_.comm_);
  if (file_.rank_ == 0) std::remove(file_.marker_path().c_str());
}

ResultsFile::ResultsFile(MPI_Comm comm, std::string path, const RunInfo& info, int compression,
                         long long resume_step)
    : comm_(comm), path_(std::move(path)), compression_(compression) {
  const auto t0 = Clock::now();
  MPI_Comm_rank(comm_, &rank_);
  MPI_Comm_size(comm_, &size_);
  // Test hook (tests/e2e/signal_checkpoint.sh): SEEDDEM_FAULT=kill-in-write:STEP
  // SIGKILLs every rank in the middle of the first snapshot at or after STEP,
  // as a batch system's hard kill can.
  if (const char* f = std::getenv("SEEDDEM_FAULT"))
    if (std::sscanf(f, "kill-in-write:%lld", &kill_in_write_step_) != 1) kill_in_write_step_ = -1;
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // errors are reported by OutputError
  shaped_ = !info.shapes.empty();
  // A restart keeps the old file when no write of it was under way when the
  // run stopped, rank 0 can read it serially and it belongs to this scene.
  // HDF5 is not crash-safe: a file killed mid-write can open fine and then
  // crash the library inside H5Literate (a double free, seen in
  // signal_checkpoint.sh's SIGKILL case), so the write marker is checked
  // first and such a file is never opened; it is set aside.
  int keep = 0;
  if (resume_step >= 0)
    on_rank0(comm_, [&] {
      if (!fs::exists(path_)) return;
      const bool interrupted = fs::exists(marker_path());
      bool ours = false;
      const hid_t f = interrupted ? -1 : H5Fopen(path_.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
      if (f >= 0) {
        try {
          ours = read_attr_string(f, "scene_name") == info.scene_name;
        } catch (const OutputError&) {
        }
        H5Fclose(f);
      }
      H5Eclear2(H5E_DEFAULT);
      if (ours) {
        keep = 1;
      } else {
        std::error_code ec;
        fs::rename(path_, path_ + ".damaged", ec);
        if (ec) throw OutputError("cannot move aside " + path_ + ": " + ec.message());
        fs::remove(marker_path(), ec);
        std::fprintf(stderr,
                     "seeddem: warning: %s %s; kept as %s.damaged. A new one starts at step %lld: "
                     "its time series is complete (from the checkpoint), the snapshots before "
                     "that step are only in the damaged file\n",
                     path_.c_str(),
                     interrupted ? "was being written when the run was stopped (it may be damaged)"
                                 : "cannot be read or belongs to another scene",
                     path_.c_str(), resume_step);
      }
    });
  MPI_Bcast(&keep, 1, MPI_INT, 0, comm_);
  const WriteMarker marker(*this);
  if (keep) {
    H5Handle file = open_file(comm_, path_, H5F_ACC_RDWR);
    if (has_link(file, "snapshots")) {
      H5Handle snaps = open_group(file, "snapshots");
      std::vector<std::string> names;
      ck(H5Literate(
             snaps, H5_INDEX_NAME, H5_ITER_INC, nullptr,
             [](hid_t, const char* name, const H5L_info_t*, void* data) -> herr_t {
               static_cast<std::vector<std::string>*>(data)->push_back(name);
               return 0;
             },
             &names),
         "H5Literate2 /snapshots");
      // Snapshots the restarted run will write again.
      for (const std::string& n : names)
        if (n.rfind("step_", 0) == 0 && std::stoll(n.substr(5)) > resume_step)
          ck(H5Ldelete(snaps, n.c_str(), H5P_DEFAULT), "H5Ldelete " + n);
        else if (n.rfind("step_", 0) == 0) {
          // (names are iterated in order, so the index is in step order)
          H5Handle g = open_group(snaps, n);
          long long contacts = -1;
          if (has_link(g, "contacts")) {
            H5Handle cg = open_group(g, "contacts");
            contacts = read_attr_ll(cg, "contacts");
          }
          index_.push_back({n, read_attr_double(g, "time"), read_attr_ll(g, "particles"), contacts});
        }
    }
    write_attr(file, "restarted_at_step", resume_step);
    write_attr(file, "ranks", static_cast<long long>(info.ranks));
    file.close("closing " + path_);
    write_index();
  } else {
    H5Handle file = create_file(comm_, path_);
    write_run_attrs(file, info);
    create_group(file, "snapshots");
    create_group(file, "timeseries");
    // Shaped scenes only: a sphere scene's file has no /shapes.
    if (!info.shapes.empty()) write_shape_table(comm_, file, info.shapes, &cost_.bytes);
    file.close("closing " + path_);
    write_index();  // (no snapshot yet: removes a stale results.xdmf)
  }
  cost_.seconds += seconds_since(t0);
}

void ResultsFile::write_snapshot(const Simulation& sim) {
  const auto t0 = Clock::now();
  const Particles& p = sim.particles;
  const std::size_t n = p.n_local;
  // Rows ordered by global id: each rank receives the gids of one equal
  // share of [0, max gid] (one alltoallv), sorts them and writes one
  // contiguous block at its MPI_Exscan offset. Contiguous blocks keep the
  // collective write and the deflate chunks simple and fast.
  // gid, material, rank, radius, x3, v3, omega3, f3; shaped scenes add
  // q (w, x, y, z), L3, shape. `shaped` is the same on every rank (the
  // shape table is), so all agree on the row width and the datasets.
  const bool shaped = !sim.shapes.empty();
  const int kRow = shaped ? 24 : 16;
  long long max_gid = -1, local_max = -1;
  for (std::size_t i = 0; i < n; ++i) local_max = std::max<long long>(local_max, p.gid[i]);
  MPI_Allreduce(&local_max, &max_gid, 1, MPI_LONG_LONG, MPI_MAX, comm_);
  const long long span = max_gid + 1;
  auto dest_of = [&](std::int64_t g) {
    return static_cast<int>(std::min<long long>(size_ - 1, g * size_ / std::max(span, 1LL)));
  };
  std::vector<int> scount(size_, 0), rcount(size_), sdisp(size_), rdisp(size_);
  for (std::size_t i = 0; i < n; ++i) scount[dest_of(p.gid[i])] += kRow;
  for (int r = 0, acc = 0; r < size_; ++r) sdisp[r] = acc, acc += scount[r];
  send_.resize(n * kRow);
  std::vector<int> fill(sdisp);
  for (std::size_t i = 0; i < n; ++i) {
    double* d = &send_[fill[dest_of(p.gid[i])]];
    fill[dest_of(p.gid[i])] += kRow;
    d[0] = static_cast<double>(p.gid[i]);
    d[1] = p.material[i];
    d[2] = rank_;
    d[3] = p.radius[i];
    for (int k = 0; k < 3; ++k) {
      d[4 + k] = p.x[i][k];
      d[7 + k] = p.v[i][k];
      d[10 + k] = p.omega[i][k];
      d[13 + k] = p.f[i][k];
    }
    if (shaped) {
      const Quat& q = p.q[i];
      d[16] = q.w(), d[17] = q.x(), d[18] = q.y(), d[19] = q.z();
      for (int k = 0; k < 3; ++k) d[20 + k] = p.angmom[i][k];
      d[23] = p.shape[i];
    }
  }
  MPI_Alltoall(scount.data(), 1, MPI_INT, rcount.data(), 1, MPI_INT, comm_);
  int total_in = 0;
  for (int r = 0; r < size_; ++r) rdisp[r] = total_in, total_in += rcount[r];
  recv_.resize(total_in);
  MPI_Alltoallv(send_.data(), scount.data(), sdisp.data(), MPI_DOUBLE, recv_.data(), rcount.data(),
                rdisp.data(), MPI_DOUBLE, comm_);
  const std::size_t mine = static_cast<std::size_t>(total_in / kRow);
  std::vector<std::size_t> order(mine);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return recv_[a * kRow] < recv_[b * kRow]; });
  long long my_rows = static_cast<long long>(mine), offset = 0, total = 0;
  MPI_Exscan(&my_rows, &offset, 1, MPI_LONG_LONG, MPI_SUM, comm_);
  if (rank_ == 0) offset = 0;  // MPI_Exscan leaves rank 0's result undefined
  MPI_Allreduce(&my_rows, &total, 1, MPI_LONG_LONG, MPI_SUM, comm_);

  const WriteMarker marker(*this);
  H5Handle file = open_file(comm_, path_, H5F_ACC_RDWR);
  H5Handle snaps = open_group(file, "snapshots");
  // A run continued from its last step writes that step again.
  if (has_link(snaps, step_name(sim.step_count())))
    ck(H5Ldelete(snaps, step_name(sim.step_count()).c_str(), H5P_DEFAULT), "H5Ldelete");
  H5Handle g = create_group(snaps, step_name(sim.step_count()));
  write_attr(g, "time", sim.time());
  write_attr(g, "step", sim.step_count());
  write_attr(g, "particles", total);
  const hsize_t T = static_cast<hsize_t>(total), O = static_cast<hsize_t>(offset),
                M = static_cast<hsize_t>(mine);
  std::vector<std::int64_t> ids(mine);
  std::vector<int> ints(mine);
  std::vector<double> buf(mine * 3);
  for (std::size_t k = 0; k < mine; ++k) ids[k] = static_cast<std::int64_t>(recv_[order[k] * kRow]);
  write_rows(g, "id", H5T_NATIVE_INT64, H5T_STD_I64LE, ids.data(), T, O, M, 1, compression_, "-",
             &cost_.bytes);
  for (std::size_t k = 0; k < mine; ++k) ints[k] = static_cast<int>(recv_[order[k] * kRow + 1]);
  write_rows(g, "material", H5T_NATIVE_INT, H5T_STD_I32LE, ints.data(), T, O, M, 1, compression_,
             "-", &cost_.bytes);
  for (std::size_t k = 0; k < mine; ++k) ints[k] = static_cast<int>(recv_[order[k] * kRow + 2]);
  write_rows(g, "rank", H5T_NATIVE_INT, H5T_STD_I32LE, ints.data(), T, O, M, 1, compression_, "-",
             &cost_.bytes);
  for (std::size_t k = 0; k < mine; ++k) buf[k] = recv_[order[k] * kRow + 3];
  write_rows(g, "radius", H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, buf.data(), T, O, M, 1, compression_,
             "m", &cost_.bytes);
  const std::pair<const char*, const char*> vecs[] = {
      {"position", "m"}, {"velocity", "m/s"}, {"angular_velocity", "rad/s"}, {"force", "N"}};
  for (int v = 0; v < 4; ++v) {
    for (std::size_t k = 0; k < mine; ++k)
      for (int c = 0; c < 3; ++c) buf[3 * k + c] = recv_[order[k] * kRow + 4 + 3 * v + c];
    write_rows(g, vecs[v].first, H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, buf.data(), T, O, M, 3,
               compression_, vecs[v].second, &cost_.bytes);
    if (kill_in_write_step_ >= 0 && sim.step_count() >= kill_in_write_step_) std::raise(SIGKILL);
  }
  if (shaped) {
    buf.resize(mine * 4);
    for (std::size_t k = 0; k < mine; ++k)
      for (int c = 0; c < 4; ++c) buf[4 * k + c] = recv_[order[k] * kRow + 16 + c];
    write_rows(g, "orientation", H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, buf.data(), T, O, M, 4,
               compression_, "-", &cost_.bytes);
    for (std::size_t k = 0; k < mine; ++k)
      for (int c = 0; c < 3; ++c) buf[3 * k + c] = recv_[order[k] * kRow + 20 + c];
    write_rows(g, "angular_momentum", H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, buf.data(), T, O, M, 3,
               compression_, "kg m^2/s", &cost_.bytes);
    for (std::size_t k = 0; k < mine; ++k) ints[k] = static_cast<int>(recv_[order[k] * kRow + 23]);
    write_rows(g, "shape", H5T_NATIVE_INT, H5T_STD_I32LE, ints.data(), T, O, M, 1, compression_,
               "-", &cost_.bytes);
  }
  long long contacts = -1;  // not written
  if (contacts_) {
    Simulation::ContactTable ct;
    // Recorded or not: the same on every rank (the run records the
    // snapshot steps; a snapshot at a stop may find none).
    if (sim.owned_contacts(ct)) {
      long long my_c = static_cast<long long>(ct.size()), off_c = 0;
      MPI_Exscan(&my_c, &off_c, 1, MPI_LONG_LONG, MPI_SUM, comm_);
      if (rank_ == 0) off_c = 0;
      MPI_Allreduce(&my_c, &contacts, 1, MPI_LONG_LONG, MPI_SUM, comm_);
      H5Handle cg = create_group(g, "contacts");
      write_attr(cg, "contacts", contacts);
      const hsize_t CT = static_cast<hsize_t>(contacts), CO = static_cast<hsize_t>(off_c),
                    CM = static_cast<hsize_t>(my_c);
      write_rows(cg, "id", H5T_NATIVE_INT64, H5T_STD_I64LE, ct.id.data(), CT, CO, CM, 2,
                 compression_, "-", &cost_.bytes);
      write_rows(cg, "points", H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, ct.points.data(), 2 * CT, 2 * CO,
                 2 * CM, 3, compression_, "m", &cost_.bytes);
      // The segment of contact i joins points 2i and 2i + 1 (XDMF Polyline).
      std::vector<std::int64_t> lines(2 * ct.size());
      for (std::size_t i = 0; i < lines.size(); ++i) lines[i] = 2 * off_c + static_cast<long long>(i);
      write_rows(cg, "lines", H5T_NATIVE_INT64, H5T_STD_I64LE, lines.data(), CT, CO, CM, 2,
                 compression_, "-", &cost_.bytes);
      write_rows(cg, "force", H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, ct.force.data(), CT, CO, CM, 3,
                 compression_, "N", &cost_.bytes);
      write_rows(cg, "normal_force", H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, ct.normal_force.data(), CT,
                 CO, CM, 1, compression_, "N", &cost_.bytes);
      write_rows(cg, "overlap", H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, ct.overlap.data(), CT, CO, CM, 1,
                 compression_, "m", &cost_.bytes);
      cg.close("closing contacts group");
    }
  }
  g.close("closing snapshot group");
  snaps.close("closing /snapshots");
  file.close("closing " + path_);
  const XdmfSnapshot entry{step_name(sim.step_count()), sim.time(), total, contacts};
  if (!index_.empty() && index_.back().group == entry.group)
    index_.back() = entry;
  else
    index_.push_back(entry);
  write_index();
  cost_.seconds += seconds_since(t0);
}

void ResultsFile::write_index() const {
  if (rank_ != 0) return;
  const fs::path h5(path_);
  fs::path xdmf = h5;
  xdmf.replace_extension(".xdmf");
  if (index_.empty()) {
    std::error_code ec;
    fs::remove(xdmf, ec);  // an earlier file's, now stale
    return;
  }
  write_xdmf_index(xdmf.string(), h5.filename().string(), index_, shaped_);
  // contacts.xdmf beside it: the force network of the snapshots with contacts.
  const fs::path cx = h5.parent_path() / "contacts.xdmf";
  if (std::any_of(index_.begin(), index_.end(), [](const XdmfSnapshot& s) { return s.contacts > 0; }))
    write_xdmf_contacts(cx.string(), h5.filename().string(), index_);
}

void ResultsFile::write_series(const std::vector<SeriesTable>& tables) {
  const auto t0 = Clock::now();
  const WriteMarker marker(*this);
  H5Handle file = open_file(comm_, path_, H5F_ACC_RDWR);
  H5Handle ts = open_or_create_group(file, "timeseries");
  write_tables(comm_, ts, tables, rows_written_, &cost_.bytes);
  ts.close("closing /timeseries");
  file.close("closing " + path_);
  cost_.seconds += seconds_since(t0);
}

void ResultsFile::write_results(const std::string& group, const std::vector<SeriesTable>& tables) {
  int any = rank_ == 0 && !tables.empty();
  MPI_Bcast(&any, 1, MPI_INT, 0, comm_);
  if (!any) return;
  const auto t0 = Clock::now();
  const WriteMarker marker(*this);
  H5Handle file = open_file(comm_, path_, H5F_ACC_RDWR);
  H5Handle g = open_or_create_group(file, group);
  std::map<std::string, std::size_t> written;  // empty: every column from row 0
  write_tables(comm_, g, tables, written, &cost_.bytes);
  g.close("closing /" + group);
  file.close("closing " + path_);
  cost_.seconds += seconds_since(t0);
}

std::vector<SeriesTable> read_result_tables(const std::string& path, const std::string& group) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  if (H5Fis_hdf5(path.c_str()) <= 0) throw OutputError(path + ": not an HDF5 file (or missing)");
  H5Handle file{ck_id(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), "cannot open " + path),
                H5Fclose};
  if (!has_link(file, group)) throw OutputError(path + ": has no group /" + group);
  H5Handle g = open_group(file, group);
  try {
    return read_tables(g);
  } catch (const std::exception& e) {
    throw OutputError(path + ": /" + group + ": " + e.what());
  }
}

// ==== checkpoints ==============================================================

void write_checkpoint(MPI_Comm comm, const std::string& path, const Simulation& sim,
                      const RunInfo& info, const RunState& state, OutputCost* cost) {
  const auto t0 = Clock::now();
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  const std::string tmp = path + ".tmp";
  double bytes = 0;
  const Particles& p = sim.particles;
  const long long n = static_cast<long long>(p.n_local);
  long long offset = 0, total = 0;
  MPI_Exscan(&n, &offset, 1, MPI_LONG_LONG, MPI_SUM, comm);
  if (rank == 0) offset = 0;
  MPI_Allreduce(&n, &total, 1, MPI_LONG_LONG, MPI_SUM, comm);
  long long gid_limit = info.gid_limit;
  if (gid_limit <= 0) {  // not given: the particles' own (collective)
    long long local = -1;
    for (std::size_t i = 0; i < p.n_local; ++i) local = std::max<long long>(local, p.gid[i]);
    MPI_Allreduce(&local, &gid_limit, 1, MPI_LONG_LONG, MPI_MAX, comm);
    gid_limit += 1;
  }
  {
    H5Handle file = create_file(comm, tmp);
    write_run_attrs(file, info);
    write_attr(file, "checkpoint_layout", static_cast<long long>(kCheckpointLayout));
    write_attr(file, "step", sim.step_count());
    write_attr(file, "time", sim.time());
    write_attr(file, "particles", total);
    // Factories add particles as the run goes: inserted_particles counts
    // them too (particles <= inserted_particles; the difference was lost).
    write_attr(file, "inserted_particles", info.particles + sim.inserted_during_run());
    write_attr(file, "factory_particles", sim.inserted_during_run());
    write_attr(file, "gid_limit", gid_limit);  // every global id is below it
    {  // the built scene's gravity and domain (issue 23: compared on restart)
      const SimulationConfig& cfg = sim.config();
      write_attr(file, "gravity",
                 std::vector<double>{cfg.gravity.x(), cfg.gravity.y(), cfg.gravity.z()});
      write_attr(file, "domain",
                 std::vector<double>{cfg.domain.lo.x(), cfg.domain.lo.y(), cfg.domain.lo.z(),
                                     cfg.domain.hi.x(), cfg.domain.hi.y(), cfg.domain.hi.z()});
    }

    {  // materials of the input (restart compatibility)
      H5Handle g = create_group(file, "materials");
      std::vector<std::string> names;
      for (const Material& m : info.materials) names.push_back(m.name);
      write_attr(g, "names", join_lines(names));
      const hsize_t nm = info.materials.size();
      std::vector<double> v(nm);
      const std::pair<const char*, double Material::*> props[] = {
          {"density", &Material::density},
          {"youngs_modulus", &Material::youngs_modulus},
          {"poisson", &Material::poisson}};
      for (const auto& [name, member] : props) {
        for (hsize_t k = 0; k < nm; ++k) v[k] = info.materials[k].*member;
        write_rows(g, name, H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, v.data(), nm, 0, rank == 0 ? nm : 0,
                   1, 0, nullptr, nullptr);
      }
    }

    {  // particles: every field, in rank order (restart does not need gid order)
      H5Handle g = create_group(file, "particles");
      const hsize_t T = total, O = offset, M = n;
      write_rows(g, "gid", H5T_NATIVE_INT64, H5T_STD_I64LE, p.gid.data(), T, O, M, 1, 0, "-",
                 &bytes);
      write_rows(g, "material", H5T_NATIVE_INT, H5T_STD_I32LE, p.material.data(), T, O, M, 1, 0,
                 "-", &bytes);
      const std::pair<const char*, const std::vector<double>*> scalars[] = {
          {"radius", &p.radius},
          {"mass", &p.mass},
          {"inv_mass", &p.inv_mass},
          {"inv_inertia", &p.inv_inertia}};
      for (const auto& [name, vec] : scalars)
        write_rows(g, name, H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, vec->data(), T, O, M, 1, 0, nullptr,
                   &bytes);
      // Eigen Vec3 is three packed doubles (static_assert below).
      static_assert(sizeof(Vec3) == 3 * sizeof(double));
      const std::pair<const char*, const std::vector<Vec3>*> vectors[] = {
          {"x", &p.x}, {"v", &p.v}, {"omega", &p.omega}, {"f", &p.f}, {"torque", &p.torque}};
      for (const auto& [name, vec] : vectors)
        write_rows(g, name, H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, vec->data()->data(), T, O, M, 3, 0,
                   nullptr, &bytes);
      if (!sim.shapes.empty()) {
        // Rigid bodies: shape index, orientation (w, x, y, z; Eigen stores
        // x, y, z, w), world angular momentum, inverse principal moments.
        write_rows(g, "shape", H5T_NATIVE_INT, H5T_STD_I32LE, p.shape.data(), T, O, M, 1, 0, "-",
                   &bytes);
        std::vector<double> q(4 * p.n_local);
        for (std::size_t i = 0; i < p.n_local; ++i) {
          q[4 * i] = p.q[i].w(), q[4 * i + 1] = p.q[i].x();
          q[4 * i + 2] = p.q[i].y(), q[4 * i + 3] = p.q[i].z();
        }
        write_rows(g, "q", H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, q.data(), T, O, M, 4, 0, nullptr,
                   &bytes);
        write_rows(g, "angmom", H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, p.angmom.data()->data(), T, O, M,
                   3, 0, nullptr, &bytes);
        write_rows(g, "inv_inertia_body", H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE,
                   p.inv_inertia_body.data()->data(), T, O, M, 3, 0, nullptr, &bytes);
      }
    }
    if (!sim.shapes.empty()) write_shape_table(comm, file, sim.shapes, &bytes);

    {  // contact springs keyed by global ids, each contact once
      HistoryStore pair, wall;
      sim.export_history(pair, wall);
      // An owned-ghost pair is listed (with the same spring) on both ranks:
      // keep it on the rank owning the lower gid. Multi-sphere springs are
      // keyed by sub-sphere ids (body gid << kSubShift | k): their owner is
      // the body's.
      const int shift = sim.shapes.has_multisphere() ? kSubShift : 0;
      std::vector<std::int64_t> owned(p.gid.begin(), p.gid.begin() + p.n_local);
      std::sort(owned.begin(), owned.end());
      std::vector<HistoryRecord>& pr = pair.records();
      pr.erase(std::remove_if(pr.begin(), pr.end(),
                              [&](const HistoryRecord& r) {
                                return !std::binary_search(owned.begin(), owned.end(),
                                                           r.key_a >> shift);
                              }),
               pr.end());
      H5Handle g = create_group(file, "history");
      for (const auto& [name, store] :
           {std::pair<const char*, HistoryStore*>{"pair", &pair}, {"wall", &wall}}) {
        const auto& rec = store->records();
        long long m = static_cast<long long>(rec.size()), off = 0, tot = 0;
        MPI_Exscan(&m, &off, 1, MPI_LONG_LONG, MPI_SUM, comm);
        if (rank == 0) off = 0;
        MPI_Allreduce(&m, &tot, 1, MPI_LONG_LONG, MPI_SUM, comm);
        std::vector<std::int64_t> keys(2 * rec.size());
        std::vector<double> xi(3 * rec.size()), normal(3 * rec.size()), roll(3 * rec.size());
        for (std::size_t k = 0; k < rec.size(); ++k) {
          keys[2 * k] = rec[k].key_a;
          keys[2 * k + 1] = rec[k].key_b;
          for (int c = 0; c < 3; ++c) xi[3 * k + c] = rec[k].xi[c];
          for (int c = 0; c < 3; ++c) normal[3 * k + c] = rec[k].normal[c];
          for (int c = 0; c < 3; ++c) roll[3 * k + c] = rec[k].roll[c];
        }
        H5Handle h = create_group(g, name);
        write_rows(h, "keys", H5T_NATIVE_INT64, H5T_STD_I64LE, keys.data(), tot, off, m, 2, 0,
                   nullptr, &bytes);
        write_rows(h, "xi", H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, xi.data(), tot, off, m, 3, 0, "m",
                   &bytes);
        // Ellipsoid pairs: the last common normal, the contact search's warm
        // start (the continued run then searches from where it stopped).
        if (store == &pair && sim.shapes.has_ellipsoid())
          write_rows(h, "normal", H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, normal.data(), tot, off, m, 3,
                     0, "-", &bytes);
        // The elastic-plastic rolling model's springs (its scenes only).
        if (sim.config().rolling == RollingModel::elastic_plastic_spring_dashpot)
          write_rows(h, "rolling_spring", H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, roll.data(), tot, off,
                     m, 3, 0, "N m", &bytes);
      }
    }

    {  // walls: poses (driven walls cannot be recomputed from a motion law)
      H5Handle g = create_group(file, "walls");
      const hsize_t nw = sim.walls.size();
      std::vector<std::string> names;
      std::vector<double> pose(nw * 21);
      std::vector<int> driven(nw);
      for (hsize_t w = 0; w < nw; ++w) {
        const Wall& wall = sim.walls[w];
        names.push_back(wall.name);
        driven[w] = wall.driven;
        double* d = &pose[21 * w];
        for (int r = 0; r < 3; ++r)
          for (int c = 0; c < 3; ++c) d[3 * r + c] = wall.pose.R(r, c);
        for (int c = 0; c < 3; ++c) {
          d[9 + c] = wall.pose.c[c];
          d[12 + c] = wall.pose.ref[c];
          d[15 + c] = wall.pose.v_ref[c];
          d[18 + c] = wall.pose.omega[c];
        }
      }
      write_attr(g, "names", join_lines(names));
      write_attr(g, "pose_columns",
                 std::string("R (row-major 9), c (3), ref (3), v_ref (3), omega (3)"));
      write_rows(g, "pose", H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, pose.data(), nw, 0,
                 rank == 0 ? nw : 0, 21, 0, nullptr, &bytes);
      write_rows(g, "driven", H5T_NATIVE_INT, H5T_STD_I32LE, driven.data(), nw, 0,
                 rank == 0 ? nw : 0, 1, 0, nullptr, &bytes);
    }

    {  // time series, scene state and output state (rank 0's data)
      std::map<std::string, std::size_t> written;
      H5Handle g = create_group(file, "series");
      write_tables(comm, g, state.series, written, &bytes);
      H5Handle s = create_group(file, "state");
      write_tables(
          comm, s,
          {state_table("scene", state.scene_state), state_table("output", state.output_state)},
          written, &bytes);
    }
    file.close("closing " + tmp);
  }
  // Only a complete, closed file gets the checkpoint's name.
  on_rank0(comm, [&] {
    fsync_path(tmp, false);
    std::error_code ec;
    fs::rename(tmp, path, ec);
    if (ec) throw OutputError("cannot rename " + tmp + " to " + path + ": " + ec.message());
    fsync_path(fs::path(path).parent_path().string(), true);
  });
  if (cost) {
    double all = 0;
    MPI_Allreduce(&bytes, &all, 1, MPI_DOUBLE, MPI_SUM, comm);
    cost->bytes += all;
    cost->seconds += seconds_since(t0);
  }
}

CheckpointHeader read_checkpoint_header(MPI_Comm comm, const std::string& path) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  H5Handle file = open_file(comm, path, H5F_ACC_RDONLY);
  CheckpointHeader h;
  if (H5Aexists(file, "checkpoint_layout") <= 0)
    throw OutputError(path + " is not a SeedDEM checkpoint (no checkpoint_layout attribute)");
  h.layout = static_cast<int>(read_attr_ll(file, "checkpoint_layout"));
  h.code_version = read_attr_string(file, "code_version");
  h.git = read_attr_string(file, "git");
  if (h.layout != kCheckpointLayout) return h;  // the rest may be laid out differently
  h.scene_name = read_attr_string(file, "scene_name");
  h.scene_type = read_attr_string(file, "scene_type");
  h.step = read_attr_ll(file, "step");
  h.time = read_attr_double(file, "time");
  h.dt = read_attr_double(file, "dt");
  h.particles = read_attr_ll(file, "particles");
  h.inserted = read_attr_ll(file, "inserted_particles");
  if (H5Aexists(file, "factory_particles") > 0) h.factory = read_attr_ll(file, "factory_particles");
  if (H5Aexists(file, "gid_limit") > 0) h.gid_limit = read_attr_ll(file, "gid_limit");
  h.ranks = static_cast<int>(read_attr_ll(file, "ranks"));
  h.input_scene = read_attr_string(file, "input_scene");
  h.overrides = split_lines(read_attr_string(file, "input_overrides"));
  h.wall_names = split_lines(read_attr_string(file, "wall_names"));
  h.region_names = split_lines(read_attr_string(file, "region_names"));
  if (H5Aexists(file, "gravity") > 0) {
    const std::vector<double> g = read_attr_doubles(file, "gravity", 3);
    h.has_gravity = true;
    h.gravity = Vec3(g[0], g[1], g[2]);
  }
  if (H5Aexists(file, "domain") > 0) {
    const std::vector<double> d = read_attr_doubles(file, "domain", 6);
    h.has_domain = true;
    h.domain_lo = Vec3(d[0], d[1], d[2]);
    h.domain_hi = Vec3(d[3], d[4], d[5]);
  }
  H5Handle g = open_group(file, "materials");
  const std::vector<std::string> names = split_lines(read_attr_string(g, "names"));
  std::vector<double> density, modulus, poisson;
  read_rows(g.get(), "density", H5T_NATIVE_DOUBLE, 0, static_cast<hsize_t>(-1), density);
  read_rows(g.get(), "youngs_modulus", H5T_NATIVE_DOUBLE, 0, static_cast<hsize_t>(-1), modulus);
  read_rows(g.get(), "poisson", H5T_NATIVE_DOUBLE, 0, static_cast<hsize_t>(-1), poisson);
  for (std::size_t k = 0; k < names.size() && k < density.size(); ++k)
    h.materials.push_back({names[k], density[k], modulus[k], poisson[k]});
  h.shapes = read_shape_table(file);
  return h;
}

std::string checkpoint_incompatibility(const CheckpointHeader& h, const RunInfo& info) {
  std::string o;
  for (const std::string& d : checkpoint_incompatibilities(h, info))
    o += (o.empty() ? "" : "; ") + d;
  return o;
}

std::vector<std::string> checkpoint_incompatibilities(const CheckpointHeader& h,
                                                      const RunInfo& info) {
  std::vector<std::string> o;
  auto diff = [&](const std::string& s) { o.push_back(s); };
  if (h.layout != kCheckpointLayout) {
    diff("checkpoint layout " + std::to_string(h.layout) + " (written by seeddem " +
         h.code_version + ") but this seeddem " + info.code_version + " reads layout " +
         std::to_string(kCheckpointLayout));
    return o;
  }
  if (h.scene_type != info.scene_type)
    diff("scene type '" + h.scene_type + "' in the checkpoint, '" + info.scene_type +
         "' in the input");
  // (Particles its factories inserted since are not the input's.)
  if (h.inserted - h.factory != info.particles)
    diff(std::to_string(h.inserted - h.factory) + " particles inserted in the checkpoint's run" +
         (h.factory > 0 ? " before its factories" : "") + ", " + std::to_string(info.particles) +
         " by the input");
  if (h.materials.size() != info.materials.size()) {
    diff(std::to_string(h.materials.size()) + " materials in the checkpoint, " +
         std::to_string(info.materials.size()) + " in the input");
  } else {
    for (std::size_t k = 0; k < h.materials.size(); ++k) {
      const Material &a = h.materials[k], &b = info.materials[k];
      std::ostringstream m;
      m.precision(10);
      if (a.name != b.name) m << " name '" << a.name << "' vs '" << b.name << "'";
      if (a.density != b.density) m << " density " << a.density << " vs " << b.density;
      if (a.youngs_modulus != b.youngs_modulus)
        m << " youngs_modulus " << a.youngs_modulus << " vs " << b.youngs_modulus;
      if (a.poisson != b.poisson) m << " poisson " << a.poisson << " vs " << b.poisson;
      if (m.tellp() > 0)
        diff("material " + std::to_string(k) + ":" + m.str() + " (checkpoint vs input)");
    }
  }
  if (h.shapes.empty() != info.shapes.empty())
    diff(h.shapes.empty() ? "the checkpoint holds spheres only, the input has shaped particles"
                          : "the checkpoint holds shaped particles, the input spheres only");
  else if (const std::string d = shape_table_difference(h.shapes, info.shapes); !d.empty())
    diff(d);
  if (h.dt != info.dt) {
    std::ostringstream m;
    m.precision(10);
    m << "time step " << h.dt << " s in the checkpoint, " << info.dt << " s in the input";
    diff(m.str());
  }
  return o;
}

RunState read_checkpoint(MPI_Comm comm, const std::string& path, Simulation& sim) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  int rank = 0, size = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &size);
  H5Handle file = open_file(comm, path, H5F_ACC_RDONLY);
  const long long step = read_attr_ll(file, "step");
  const double time = read_attr_double(file, "time");

  // Particles: rank r reads block r of the rows; setup() migrates them.
  H5Handle g = open_group(file, "particles");
  const hsize_t total = dataset_rows(g, "gid");
  const hsize_t lo = total * rank / size, hi = total * (rank + 1) / size, n = hi - lo;
  Particles& p = sim.particles;
  p = Particles();
  // Rigid bodies: the arrays exist before they are filled.
  const bool shaped = has_link(g, "q");
  if (shaped != !sim.shapes.empty())
    throw OutputError(path + (shaped ? ": the checkpoint holds shaped particles, the scene none"
                                     : ": the checkpoint has no orientations, the scene has "
                                       "shaped particles"));
  if (shaped) p.enable_shapes();
  p.resize(n);
  p.n_local = n;
  std::vector<std::int64_t> gid;
  std::vector<int> material;
  read_rows(g.get(), "gid", H5T_NATIVE_INT64, lo, n, gid);
  read_rows(g.get(), "material", H5T_NATIVE_INT, lo, n, material);
  std::copy(gid.begin(), gid.end(), p.gid.begin());
  std::copy(material.begin(), material.end(), p.material.begin());
  std::vector<double> buf;
  const std::pair<const char*, std::vector<double>*> scalars[] = {{"radius", &p.radius},
                                                                  {"mass", &p.mass},
                                                                  {"inv_mass", &p.inv_mass},
                                                                  {"inv_inertia", &p.inv_inertia}};
  for (const auto& [name, vec] : scalars) {
    read_rows(g.get(), name, H5T_NATIVE_DOUBLE, lo, n, buf);
    std::copy(buf.begin(), buf.end(), vec->begin());
  }
  const std::pair<const char*, std::vector<Vec3>*> vectors[] = {
      {"x", &p.x}, {"v", &p.v}, {"omega", &p.omega}, {"f", &p.f}, {"torque", &p.torque}};
  for (const auto& [name, vec] : vectors) {
    read_rows(g.get(), name, H5T_NATIVE_DOUBLE, lo, n, buf);
    for (hsize_t k = 0; k < n; ++k) (*vec)[k] = Vec3(buf[3 * k], buf[3 * k + 1], buf[3 * k + 2]);
  }
  if (shaped) {
    std::vector<int> shape;
    read_rows(g.get(), "shape", H5T_NATIVE_INT, lo, n, shape);
    for (hsize_t k = 0; k < n; ++k) {
      if (shape[k] >= static_cast<int>(sim.shapes.shapes.size()))
        throw OutputError(path + ": particle " + std::to_string(p.gid[k]) + " has shape " +
                          std::to_string(shape[k]) + ", the scene has " +
                          std::to_string(sim.shapes.shapes.size()) + " shapes");
      p.shape[k] = shape[k];
    }
    read_rows(g.get(), "q", H5T_NATIVE_DOUBLE, lo, n, buf);
    for (hsize_t k = 0; k < n; ++k)  // as written: no renormalisation
      p.q[k] = Quat(buf[4 * k], buf[4 * k + 1], buf[4 * k + 2], buf[4 * k + 3]);
    const std::pair<const char*, std::vector<Vec3>*> body[] = {
        {"angmom", &p.angmom}, {"inv_inertia_body", &p.inv_inertia_body}};
    for (const auto& [name, vec] : body) {
      read_rows(g.get(), name, H5T_NATIVE_DOUBLE, lo, n, buf);
      for (hsize_t k = 0; k < n; ++k) (*vec)[k] = Vec3(buf[3 * k], buf[3 * k + 1], buf[3 * k + 2]);
    }
  }

  // Contact history: every rank reads all of it (the first rebuild keeps
  // what its particles need and drops the rest).
  HistoryStore stores[2];
  H5Handle hg = open_group(file, "history");
  const char* which[2] = {"pair", "wall"};
  for (int s = 0; s < 2; ++s) {
    H5Handle h = open_group(hg, which[s]);
    std::vector<std::int64_t> keys;
    std::vector<double> xi, normal, roll;
    read_rows(h.get(), "keys", H5T_NATIVE_INT64, 0, static_cast<hsize_t>(-1), keys);
    read_rows(h.get(), "xi", H5T_NATIVE_DOUBLE, 0, static_cast<hsize_t>(-1), xi);
    if (has_link(h.get(), "normal"))
      read_rows(h.get(), "normal", H5T_NATIVE_DOUBLE, 0, static_cast<hsize_t>(-1), normal);
    if (has_link(h.get(), "rolling_spring"))
      read_rows(h.get(), "rolling_spring", H5T_NATIVE_DOUBLE, 0, static_cast<hsize_t>(-1), roll);
    auto vec_at = [](const std::vector<double>& v, std::size_t k) {
      return v.empty() ? Vec3::Zero() : Vec3(v[3 * k], v[3 * k + 1], v[3 * k + 2]);
    };
    for (std::size_t k = 0; k < keys.size() / 2; ++k)
      stores[s].add(keys[2 * k], keys[2 * k + 1], vec_at(xi, k), vec_at(normal, k),
                    vec_at(roll, k));
  }

  // Walls: same count and names as the scene built from the input.
  H5Handle wg = open_group(file, "walls");
  const std::vector<std::string> names = split_lines(read_attr_string(wg, "names"));
  if (names.size() != sim.walls.size())
    throw OutputError(path + ": " + std::to_string(names.size()) + " walls in the checkpoint, " +
                      std::to_string(sim.walls.size()) + " in the input");
  std::vector<double> pose;
  std::vector<int> driven;
  read_rows(wg.get(), "pose", H5T_NATIVE_DOUBLE, 0, static_cast<hsize_t>(-1), pose);
  read_rows(wg.get(), "driven", H5T_NATIVE_INT, 0, static_cast<hsize_t>(-1), driven);
  for (std::size_t w = 0; w < names.size(); ++w) {
    if (names[w] != sim.walls[w].name)
      throw OutputError(path + ": wall " + std::to_string(w) + " is '" + names[w] +
                        "' in the checkpoint, '" + sim.walls[w].name + "' in the input");
    Pose ps;
    const double* d = &pose[21 * w];
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) ps.R(r, c) = d[3 * r + c];
    ps.c = Vec3(d[9], d[10], d[11]);
    ps.ref = Vec3(d[12], d[13], d[14]);
    ps.v_ref = Vec3(d[15], d[16], d[17]);
    ps.omega = Vec3(d[18], d[19], d[20]);
    sim.walls[w].pose = ps;
    if (driven[w]) sim.set_wall_pose(static_cast<int>(w), ps);
  }
  // Particles lost before the checkpoint (they left the domain): counted
  // on rank 0, so that the run's lost_particles covers the whole run.
  const long long lost_before =
      rank == 0 ? read_attr_ll(file, "inserted_particles") - read_attr_ll(file, "particles") : 0;
  sim.restore_state(time, step, std::move(stores[0]), std::move(stores[1]), lost_before);
  sim.set_inserted_during_run(H5Aexists(file, "factory_particles") > 0
                                  ? read_attr_ll(file, "factory_particles")
                                  : 0);

  RunState state;
  {
    H5Handle sg = open_group(file, "series");
    state.series = read_tables(sg);
    H5Handle st = open_group(file, "state");
    for (const SeriesTable& t : read_tables(st)) {
      auto& target = t.name == "scene" ? state.scene_state : state.output_state;
      for (const SeriesColumn& c : t.columns) target[c.name] = c.values;
    }
  }
  return state;  // handles close in reverse order (groups before the file)
}

std::string resolve_restart(const std::string& spec) {
  // A step number: digits only, within 64 bits (std::from_chars: no
  // exception, unlike std::stoll, for "99999999999999999999").
  auto parse_step = [](const std::string& digits, long long& out) {
    if (digits.empty() || !std::all_of(digits.begin(), digits.end(), ::isdigit)) return false;
    const auto r = std::from_chars(digits.data(), digits.data() + digits.size(), out);
    return r.ec == std::errc() && r.ptr == digits.data() + digits.size();
  };
  std::string path = spec;
  long long step = -1;
  const auto colon = spec.rfind(':');
  if (colon != std::string::npos && !fs::exists(spec)) {
    const std::string tail = spec.substr(colon + 1);
    if (!parse_step(tail, step))
      throw OutputError("--restart " + spec + ": '" + tail +
                        "' is not a step number (expected PATH or PATH:STEP with STEP a "
                        "non-negative integer below 2^63)");
    path = spec.substr(0, colon);
  }
  while (path.size() > 1 && path.back() == '/') path.pop_back();
  const fs::path fp(path);
  const bool is_results = fp.filename() == "results.h5";
  // RESULTS.h5 names its folder: it may be missing (e.g. set aside after a
  // kill) while the checkpoints next to it are fine.
  if (!fs::exists(fp) && !(is_results && fs::is_directory(fp.parent_path() / "checkpoints")))
    throw OutputError("--restart: " + path + " does not exist");
  if (!fs::is_directory(fp) && !is_results) {
    // A file the user names is the checkpoint to continue (validated next),
    // never a stand-in for the newest one next to it (issue 23).
    if (step >= 0)
      throw OutputError("--restart " + spec +
                        ": STEP goes with results.h5 or an output folder, not with a checkpoint "
                        "file");
    if (!fs::is_regular_file(fp))
      throw OutputError("--restart: " + path + " is neither a checkpoint file nor a folder");
    return path;
  }
  // An output folder (or its checkpoints/ folder itself) or its results.h5:
  // the newest complete checkpoint in its checkpoints/ folder, or STEP's.
  const fs::path dir = fs::is_directory(fp) && fp.filename() == "checkpoints"
                           ? fp
                           : (fs::is_directory(fp) ? fp : fp.parent_path()) / "checkpoints";
  if (!fs::is_directory(dir))
    throw OutputError("--restart " + spec + ": no complete checkpoint in " + dir.string() +
                      " (no such folder; give an output folder, its results.h5, or a "
                      "checkpoint file)");
  long long best = -1;
  std::string best_path;
  std::error_code ec;
  std::string have;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    // checkpoint_<step>.h5 only: a .tmp is an unfinished write.
    if (name.rfind("checkpoint_", 0) != 0 || e.path().extension() != ".h5") continue;
    have += " " + name;
    long long s = -1;
    if (!parse_step(name.substr(11, name.size() - 11 - 3), s)) continue;
    if ((step < 0 && s > best) || s == step) best = s, best_path = e.path().string();
  }
  if (best_path.empty())
    throw OutputError("--restart " + spec + ": " +
                      (step >= 0 ? "no checkpoint of step " + std::to_string(step)
                                 : std::string("no complete checkpoint")) +
                      " in " + dir.string() + (have.empty() ? "" : " (have:" + have + ")"));
  return best_path;
}

}  // namespace seeddem
