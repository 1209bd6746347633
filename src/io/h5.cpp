#include "granmix/io/h5.hpp"

#include <hdf5.h>

#include "granmix/core/error.hpp"
#include "granmix/version.hpp"

namespace granmix::io {

namespace {
hid_t fid(long f) { return static_cast<hid_t>(f); }

/// Open a group path, creating the missing parts.
hid_t open_group(hid_t file, const std::string& path) {
  hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
  H5Pset_create_intermediate_group(lcpl, 1);
  hid_t g;
  if (H5Lexists(file, path.c_str(), H5P_DEFAULT) > 0)
    g = H5Gopen2(file, path.c_str(), H5P_DEFAULT);
  else
    g = H5Gcreate2(file, path.c_str(), lcpl, H5P_DEFAULT, H5P_DEFAULT);
  H5Pclose(lcpl);
  if (g < 0) throw core::RunError("HDF5: cannot create group " + path);
  return g;
}

void write_dataset(hid_t loc, const std::string& name, hid_t type, const std::vector<hsize_t>& dims, const void* data) {
  hid_t space = H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
  hid_t ds = H5Dcreate2(loc, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  if (ds < 0) {
    H5Sclose(space);
    throw core::RunError("HDF5: cannot create dataset " + name);
  }
  if (H5Dwrite(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0) {
    H5Dclose(ds);
    H5Sclose(space);
    throw core::RunError("HDF5: cannot write dataset " + name);
  }
  H5Dclose(ds);
  H5Sclose(space);
}

void string_attr(hid_t loc, const std::string& name, const std::string& value) {
  hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, value.empty() ? 1 : value.size());
  H5Tset_strpad(type, H5T_STR_NULLTERM);
  hid_t space = H5Screate(H5S_SCALAR);
  if (H5Aexists(loc, name.c_str()) > 0) H5Adelete(loc, name.c_str());
  hid_t a = H5Acreate2(loc, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(a, type, value.empty() ? "" : value.c_str());
  H5Aclose(a);
  H5Sclose(space);
  H5Tclose(type);
}

void double_attr(hid_t loc, const std::string& name, double value) {
  hid_t space = H5Screate(H5S_SCALAR);
  if (H5Aexists(loc, name.c_str()) > 0) H5Adelete(loc, name.c_str());
  hid_t a = H5Acreate2(loc, name.c_str(), H5T_NATIVE_DOUBLE, space, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(a, H5T_NATIVE_DOUBLE, &value);
  H5Aclose(a);
  H5Sclose(space);
}

void int_array_attr(hid_t loc, const std::string& name, const std::vector<int>& v) {
  hsize_t n = v.size();
  hid_t space = H5Screate_simple(1, &n, nullptr);
  hid_t a = H5Acreate2(loc, name.c_str(), H5T_NATIVE_INT, space, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(a, H5T_NATIVE_INT, v.data());
  H5Aclose(a);
  H5Sclose(space);
}
}  // namespace

H5Writer::H5Writer(const std::string& path) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // errors are reported by return codes, with our own messages
  const hid_t f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (f < 0) throw core::InputError("output.file = \"" + path + "\" cannot be created (check the folder exists and is writable)");
  file_ = static_cast<long>(f);
  hid_t h5md = open_group(f, "h5md");
  int_array_attr(h5md, "version", {1, 1});
  hid_t author = open_group(f, "h5md/author");
  string_attr(author, "name", "granmix user");
  H5Gclose(author);
  hid_t creator = open_group(f, "h5md/creator");
  string_attr(creator, "name", "granmix");
  string_attr(creator, "version", GRANMIX_VERSION);
  H5Gclose(creator);
  H5Gclose(h5md);
}

H5Writer::~H5Writer() {
  if (file_ >= 0) H5Fclose(fid(file_));
}

void H5Writer::scene(const std::string& toml_text) {
  hid_t g = open_group(fid(file_), "granmix");
  hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, toml_text.size() + 1);
  hid_t space = H5Screate(H5S_SCALAR);
  hid_t ds = H5Dcreate2(g, "scene", type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  H5Dwrite(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, toml_text.c_str());
  H5Dclose(ds);
  H5Sclose(space);
  H5Tclose(type);
  H5Gclose(g);
  H5Fflush(fid(file_), H5F_SCOPE_GLOBAL);
}

void H5Writer::attributes(const std::string& group, const std::vector<std::pair<std::string, double>>& values) {
  hid_t g = open_group(fid(file_), group);
  for (const auto& [k, v] : values) double_attr(g, k, v);
  H5Gclose(g);
  H5Fflush(fid(file_), H5F_SCOPE_GLOBAL);
}

void H5Writer::string_attributes(const std::string& group,
                                 const std::vector<std::pair<std::string, std::string>>& values) {
  hid_t g = open_group(fid(file_), group);
  for (const auto& [k, v] : values) string_attr(g, k, v);
  H5Gclose(g);
}

void H5Writer::observable(const std::string& name, const std::vector<double>& time, const std::vector<double>& values,
                          int width) {
  hid_t g = open_group(fid(file_), "observables/" + name);
  const hsize_t T = time.size();
  std::vector<long long> step(T);
  for (hsize_t i = 0; i < T; ++i) step[i] = static_cast<long long>(i);
  write_dataset(g, "step", H5T_NATIVE_LLONG, {T}, step.data());
  write_dataset(g, "time", H5T_NATIVE_DOUBLE, {T}, time.data());
  if (width == 1)
    write_dataset(g, "value", H5T_NATIVE_DOUBLE, {T}, values.data());
  else
    write_dataset(g, "value", H5T_NATIVE_DOUBLE, {T, static_cast<hsize_t>(width)}, values.data());
  H5Gclose(g);
  H5Fflush(fid(file_), H5F_SCOPE_GLOBAL);
}

void H5Writer::snapshots(const std::vector<core::Snapshot>& snaps) {
  if (snaps.empty()) return;
  const hid_t f = fid(file_);
  const auto& s0 = snaps.front();
  const hsize_t N = s0.size(), S = snaps.size();
  hid_t box = open_group(f, "particles/all/box");
  {
    hsize_t three = 3;
    hid_t space = H5Screate_simple(1, &three, nullptr);
    hid_t scalar = H5Screate(H5S_SCALAR);
    hid_t a = H5Acreate2(box, "dimension", H5T_NATIVE_INT, scalar, H5P_DEFAULT, H5P_DEFAULT);
    const int d = 3;
    H5Awrite(a, H5T_NATIVE_INT, &d);
    H5Aclose(a);
    H5Sclose(scalar);
    hid_t st = H5Tcopy(H5T_C_S1);
    H5Tset_size(st, 9);
    const char b[3][9] = {"periodic", "periodic", "periodic"};
    a = H5Acreate2(box, "boundary", st, space, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(a, st, b);
    H5Aclose(a);
    H5Tclose(st);
    H5Sclose(space);
    const double edges[3] = {s0.L, s0.L, s0.L};
    write_dataset(box, "edges", H5T_NATIVE_DOUBLE, {3}, edges);
  }
  H5Gclose(box);
  std::vector<long long> step(S);
  std::vector<double> time(S), cpp(S), pos(S * N * 3), vel(S * N * 3);
  for (hsize_t k = 0; k < S; ++k) {
    const auto& s = snaps[k];
    if (s.size() != N) throw core::RunError("HDF5: snapshots of different particle numbers");
    step[k] = static_cast<long long>(k);
    time[k] = s.time;
    cpp[k] = s.cpp;
    for (hsize_t i = 0; i < N; ++i) {
      pos[(k * N + i) * 3 + 0] = s.x[i];
      pos[(k * N + i) * 3 + 1] = s.y[i];
      pos[(k * N + i) * 3 + 2] = s.z[i];
      vel[(k * N + i) * 3 + 0] = s.vx[i];
      vel[(k * N + i) * 3 + 1] = s.vy[i];
      vel[(k * N + i) * 3 + 2] = s.vz[i];
    }
  }
  for (const char* what : {"position", "velocity"}) {
    hid_t g = open_group(f, std::string("particles/all/") + what);
    write_dataset(g, "step", H5T_NATIVE_LLONG, {S}, step.data());
    write_dataset(g, "time", H5T_NATIVE_DOUBLE, {S}, time.data());
    write_dataset(g, "cpp", H5T_NATIVE_DOUBLE, {S}, cpp.data());
    write_dataset(g, "value", H5T_NATIVE_DOUBLE, {S, N, 3}, what[0] == 'p' ? pos.data() : vel.data());
    H5Gclose(g);
  }
  hid_t all = open_group(f, "particles/all");
  std::vector<int> species(s0.species.begin(), s0.species.end());
  std::vector<double> mass(N);
  for (hsize_t i = 0; i < N; ++i) mass[i] = s0.mass[static_cast<std::size_t>(species[i])];
  write_dataset(all, "species", H5T_NATIVE_INT, {N}, species.data());
  write_dataset(all, "mass", H5T_NATIVE_DOUBLE, {N}, mass.data());
  std::vector<double> diam(N);
  for (hsize_t i = 0; i < N; ++i) diam[i] = s0.diameter[static_cast<std::size_t>(species[i])];
  write_dataset(all, "diameter", H5T_NATIVE_DOUBLE, {N}, diam.data());
  H5Gclose(all);
  H5Fflush(f, H5F_SCOPE_GLOBAL);
}

std::vector<double> h5_read_doubles(const std::string& path, const std::string& dataset, std::vector<std::size_t>* shape) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) throw core::InputError(path + " is not a readable HDF5 file");
  hid_t ds = H5Dopen2(f, dataset.c_str(), H5P_DEFAULT);
  if (ds < 0) {
    H5Fclose(f);
    throw core::InputError(path + " has no dataset " + dataset);
  }
  hid_t space = H5Dget_space(ds);
  const int rank = H5Sget_simple_extent_ndims(space);
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank > 0 ? rank : 0));
  if (rank > 0) H5Sget_simple_extent_dims(space, dims.data(), nullptr);
  std::size_t total = 1;
  for (auto d : dims) total *= d;
  std::vector<double> out(total);
  H5Dread(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data());
  if (shape) shape->assign(dims.begin(), dims.end());
  H5Sclose(space);
  H5Dclose(ds);
  H5Fclose(f);
  return out;
}

std::string h5_read_string(const std::string& path, const std::string& dataset) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) throw core::InputError(path + " is not a readable HDF5 file");
  hid_t ds = H5Dopen2(f, dataset.c_str(), H5P_DEFAULT);
  if (ds < 0) {
    H5Fclose(f);
    throw core::InputError(path + " has no dataset " + dataset);
  }
  hid_t type = H5Dget_type(ds);
  const std::size_t n = H5Tget_size(type);
  std::string out(n, '\0');
  H5Dread(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data());
  H5Tclose(type);
  H5Dclose(ds);
  H5Fclose(f);
  out.resize(out.find('\0') == std::string::npos ? out.size() : out.find('\0'));
  return out;
}

}  // namespace granmix::io
