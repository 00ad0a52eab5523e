// SPDX-License-Identifier: MIT
#include "pneutune/io/atomic_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "pneutune/io/error.h"

namespace pneutune {

namespace {
std::atomic<unsigned> g_tmp_counter{0};

// Temporaries a signal handler must remove. The handler only reads `armed` and the path it
// guards (lock-free atomics and unlink are async-signal-safe); a slot's path is written before
// it is armed and is not reused until it is disarmed.
constexpr int kSlots = 32;
constexpr std::size_t kMaxPath = 4096;
struct TemporarySlot {
  std::atomic<bool> claimed{false};
  std::atomic<bool> armed{false};
  char path[kMaxPath] = {};
};
TemporarySlot g_slots[kSlots];
static_assert(std::atomic<bool>::is_always_lock_free);

int RegisterTemporary(const std::string& tmp) {
  if (tmp.size() >= kMaxPath) return -1;
  for (int i = 0; i < kSlots; ++i) {
    bool expected = false;
    if (!g_slots[i].claimed.compare_exchange_strong(expected, true)) continue;
    std::memcpy(g_slots[i].path, tmp.c_str(), tmp.size() + 1);
    g_slots[i].armed.store(true, std::memory_order_release);
    return i;
  }
  return -1;  // more than kSlots outputs open at once: that one is not removed on a signal
}

// Frees the slot (if any) and forgets it.
void Unregister(int& slot) {
  if (slot < 0) return;
  g_slots[slot].armed.store(false, std::memory_order_release);
  g_slots[slot].claimed.store(false, std::memory_order_release);
  slot = -1;
}

extern "C" void RemoveTemporariesAndDie(int sig) {
  for (TemporarySlot& s : g_slots) {
    if (s.armed.load(std::memory_order_acquire)) ::unlink(s.path);
  }
  struct sigaction dfl {};
  dfl.sa_handler = SIG_DFL;
  sigemptyset(&dfl.sa_mask);
  sigaction(sig, &dfl, nullptr);
  ::raise(sig);
}
// The file a write of `path` replaces: `path`, or the file it names if it is a symbolic link.
std::string LinkTarget(const std::string& path, bool exists) {
  struct stat lst {};
  if (exists && ::lstat(path.c_str(), &lst) == 0 && S_ISLNK(lst.st_mode)) {
    std::error_code ec;
    const std::filesystem::path resolved = std::filesystem::canonical(path, ec);
    if (!ec) return resolved.string();
  }
  return path;
}

std::string TemporaryName(const std::string& target) {
  return target + ".tmp." + std::to_string(::getpid()) + "." + std::to_string(g_tmp_counter++);
}
}  // namespace

std::string ProbeOutputFile(const std::string& path) {
  struct stat st {};
  const bool exists = ::stat(path.c_str(), &st) == 0;
  if (exists && !S_ISREG(st.st_mode) && !S_ISDIR(st.st_mode)) return "";  // written directly
  // The temporary AtomicFile would write, created and removed at once. A folder can look
  // writable and still refuse every new file: /proc, /sys and read-only mounts do.
  const std::string tmp = TemporaryName(LinkTarget(path, exists));
  int slot = RegisterTemporary(tmp);
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
  const int err = errno;
  if (fd >= 0) {
    ::close(fd);
    ::unlink(tmp.c_str());
  }
  Unregister(slot);
  return fd >= 0 ? std::string() : std::string(std::strerror(err));
}

void RemoveTemporariesOnSignal() {
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) {
    struct sigaction old {};
    if (sigaction(sig, nullptr, &old) != 0 || old.sa_handler != SIG_DFL) continue;  // keep nohup's SIG_IGN
    struct sigaction sa {};
    sa.sa_handler = RemoveTemporariesAndDie;
    sigemptyset(&sa.sa_mask);
    sigaction(sig, &sa, nullptr);
  }
}

AtomicFile::AtomicFile(std::string path) : path_(std::move(path)), target_(path_) {
  struct stat st {};
  const bool exists = ::stat(path_.c_str(), &st) == 0;  // follows symbolic links
  if (exists && !S_ISREG(st.st_mode) && !S_ISDIR(st.st_mode)) {
    direct_ = true;
    f_ = std::fopen(path_.c_str(), "wb");
    if (!f_) throw InputError(path_ + ": cannot open for writing: " + std::strerror(errno));
    return;
  }
  target_ = LinkTarget(path_, exists);
  tmp_ = TemporaryName(target_);
  f_ = std::fopen(tmp_.c_str(), "wb");
  if (!f_) throw InputError(path_ + ": cannot open for writing: " + std::strerror(errno));
  slot_ = RegisterTemporary(tmp_);
  if (exists && S_ISREG(st.st_mode)) ::fchmod(::fileno(f_), st.st_mode & 07777);
}

AtomicFile::~AtomicFile() {
  if (f_) {
    std::fclose(f_);
    if (!direct_) std::remove(tmp_.c_str());
  }
  Unregister(slot_);
}

void AtomicFile::Write(const std::string& s) {
  if (!f_) throw InputError(path_ + ": write after commit");
  if (std::fwrite(s.data(), 1, s.size(), f_) != s.size()) {
    throw InputError(path_ + ": write failed: " + std::strerror(errno));
  }
}

void AtomicFile::Commit() {
  if (!f_) throw InputError(path_ + ": committed twice");
  if (direct_) {
    // A device or pipe: nothing to sync or rename, but a full device (/dev/full) must fail.
    const bool ok = std::fflush(f_) == 0;
    const int err = errno;
    const bool closed = std::fclose(f_) == 0;
    f_ = nullptr;
    if (!ok || !closed) throw InputError(path_ + ": write failed: " + std::strerror(ok ? errno : err));
    return;
  }
  const bool ok = std::fflush(f_) == 0 && ::fsync(::fileno(f_)) == 0;
  const int err = errno;
  const bool closed = std::fclose(f_) == 0;
  f_ = nullptr;
  if (!ok || !closed) {
    std::remove(tmp_.c_str());
    Unregister(slot_);
    throw InputError(path_ + ": write failed: " + std::strerror(err));
  }
  if (std::rename(tmp_.c_str(), target_.c_str()) != 0) {
    const int e = errno;
    std::remove(tmp_.c_str());
    Unregister(slot_);
    throw InputError(path_ + ": cannot replace file: " + std::strerror(e));
  }
  Unregister(slot_);
}

void WriteFileAtomic(const std::string& path, const std::string& content) {
  AtomicFile f(path);
  f.Write(content);
  f.Commit();
}

std::string ReadFile(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw InputError(path + ": is a directory, expected a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open: " + std::strerror(errno));
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw InputError(path + ": read failed");
  return ss.str();
}

bool SameFile(const std::string& a, const std::string& b) {
  namespace fs = std::filesystem;
  std::error_code ea, eb;
  const fs::path pa = fs::weakly_canonical(fs::absolute(a, ea), ea);
  const fs::path pb = fs::weakly_canonical(fs::absolute(b, eb), eb);
  if (!ea && !eb && pa == pb) return true;
  struct stat sa {
  }, sb{};
  return ::stat(a.c_str(), &sa) == 0 && ::stat(b.c_str(), &sb) == 0 && sa.st_dev == sb.st_dev &&
         sa.st_ino == sb.st_ino;
}

void RefuseOverwrite(const std::string& output, const std::vector<std::string>& inputs) {
  for (const auto& in : inputs) {
    if (SameFile(output, in)) {
      throw InputError(output + ": output would overwrite the input " + in + "; choose another output file");
    }
  }
}

}  // namespace pneutune
