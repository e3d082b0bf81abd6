/* An LD_PRELOAD shim that makes one folder behave like a file system that
 * fills up or turns read-only, for the output-fault tests on machines
 * where a tmpfs cannot be mounted (issue 23: those checks used to skip).
 *
 *   FAULTY_FS_DIR=/abs/folder        the folder (and everything below it)
 *   FAULTY_FS_AFTER_BYTES=N          bytes this process may write there
 *   FAULTY_FS_ERRNO=ENOSPC|EROFS     what every later write, and (EROFS)
 *                                    every later open for writing, rename,
 *                                    unlink and mkdir there, fails with
 *
 * Each process counts its own bytes (every MPI rank, mpirun too). Writes
 * are matched by the path of their descriptor (/proc/self/fd), opens and
 * renames by their path argument. Built by the test script with cc.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <sys/uio.h>
#include <unistd.h>

static const char* dir_;
static size_t dir_len_;
static long long budget_ = -1;
static int err_ = ENOSPC;
static long long written_;

static void init(void) {
  static int done;
  if (done) return;
  done = 1;
  dir_ = getenv("FAULTY_FS_DIR");
  dir_len_ = dir_ ? strlen(dir_) : 0;
  const char* b = getenv("FAULTY_FS_AFTER_BYTES");
  budget_ = b ? atoll(b) : -1;
  const char* e = getenv("FAULTY_FS_ERRNO");
  err_ = e && strcmp(e, "EROFS") == 0 ? EROFS : ENOSPC;
}

static int under_dir(const char* path) {
  if (!dir_ || !dir_len_ || !path) return 0;
  char abs[PATH_MAX];
  if (path[0] != '/') {
    if (!getcwd(abs, sizeof abs)) return 0;
    size_t n = strlen(abs);
    snprintf(abs + n, sizeof abs - n, "/%s", path);
    path = abs;
  }
  return strncmp(path, dir_, dir_len_) == 0 && (path[dir_len_] == '/' || path[dir_len_] == 0);
}

static int fd_under_dir(int fd) {
  if (!dir_) return 0;
  char link[64], target[PATH_MAX];
  snprintf(link, sizeof link, "/proc/self/fd/%d", fd);
  ssize_t n = readlink(link, target, sizeof target - 1);
  if (n <= 0) return 0;
  target[n] = 0;
  return under_dir(target);
}

static int exhausted(void) { return budget_ >= 0 && written_ >= budget_; }

/* 1: the write must fail (errno set). */
static int fail_write(int fd, size_t count) {
  init();
  if (budget_ < 0 || !fd_under_dir(fd)) return 0;
  if (exhausted()) {
    errno = err_;
    return 1;
  }
  written_ += (long long)count;
  return 0;
}

static int fail_path(const char* path) {
  init();
  if (err_ != EROFS || !exhausted() || !under_dir(path)) return 0;
  errno = EROFS;
  return 1;
}

#define REAL(name) \
  static __typeof__(name)* real_##name; \
  if (!real_##name) real_##name = (__typeof__(name)*)dlsym(RTLD_NEXT, #name)

ssize_t write(int fd, const void* buf, size_t count) {
  REAL(write);
  if (fail_write(fd, count)) return -1;
  return real_write(fd, buf, count);
}
ssize_t pwrite(int fd, const void* buf, size_t count, off_t off) {
  REAL(pwrite);
  if (fail_write(fd, count)) return -1;
  return real_pwrite(fd, buf, count, off);
}
ssize_t pwrite64(int fd, const void* buf, size_t count, off_t off) {
  REAL(pwrite64);
  if (fail_write(fd, count)) return -1;
  return real_pwrite64(fd, buf, count, off);
}
static size_t iov_bytes(const struct iovec* iov, int n) {
  size_t s = 0;
  for (int i = 0; i < n; ++i) s += iov[i].iov_len;
  return s;
}
ssize_t writev(int fd, const struct iovec* iov, int n) {
  REAL(writev);
  if (fail_write(fd, iov_bytes(iov, n))) return -1;
  return real_writev(fd, iov, n);
}
ssize_t pwritev(int fd, const struct iovec* iov, int n, off_t off) {
  REAL(pwritev);
  if (fail_write(fd, iov_bytes(iov, n))) return -1;
  return real_pwritev(fd, iov, n, off);
}
static int wants_write(int flags) { return (flags & (O_WRONLY | O_RDWR | O_CREAT | O_TRUNC)) != 0; }
/* The mode argument of an open that creates a file (O_CREAT, O_TMPFILE). */
#define OPEN_MODE(flags, mode)             \
  mode_t mode = 0;                         \
  if ((flags) & (O_CREAT | O_TMPFILE)) {   \
    va_list ap;                            \
    va_start(ap, flags);                   \
    mode = va_arg(ap, mode_t);             \
    va_end(ap);                            \
  }
int open(const char* path, int flags, ...) {
  REAL(open);
  OPEN_MODE(flags, mode);
  if (wants_write(flags) && fail_path(path)) return -1;
  return real_open(path, flags, mode);
}
int open64(const char* path, int flags, ...) {
  REAL(open64);
  OPEN_MODE(flags, mode);
  if (wants_write(flags) && fail_path(path)) return -1;
  return real_open64(path, flags, mode);
}
int openat(int dirfd, const char* path, int flags, ...) {
  REAL(openat);
  OPEN_MODE(flags, mode);
  if (wants_write(flags) && (path[0] == '/' || dirfd == AT_FDCWD) && fail_path(path)) return -1;
  return real_openat(dirfd, path, flags, mode);
}
int rename(const char* a, const char* b) {
  REAL(rename);
  if (fail_path(a) || fail_path(b)) return -1;
  return real_rename(a, b);
}
int unlink(const char* p) {
  REAL(unlink);
  if (fail_path(p)) return -1;
  return real_unlink(p);
}
int mkdir(const char* p, mode_t m) {
  REAL(mkdir);
  if (fail_path(p)) return -1;
  return real_mkdir(p, m);
}
int renameat(int da, const char* a, int db, const char* b) {
  REAL(renameat);
  if (((a[0] == '/' || da == AT_FDCWD) && fail_path(a)) ||
      ((b[0] == '/' || db == AT_FDCWD) && fail_path(b)))
    return -1;
  return real_renameat(da, a, db, b);
}
