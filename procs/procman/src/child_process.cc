#include "jolt/procman/child_process.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

extern char** environ;

namespace jolt::procman {
namespace {

bool isExecutableFile(const std::string& path) {
  struct stat info {};
  return stat(path.c_str(), &info) == 0 && S_ISREG(info.st_mode) && access(path.c_str(), X_OK) == 0;
}

// Only async-signal-safe calls between fork and exec: the parent may have other threads (LCM).
[[noreturn]] void execChild(pid_t parent, int out_fd, int err_fd, const char* path,
                            char* const* argv, char* const* envp) {
  setpgid(0, 0);
  prctl(PR_SET_PDEATHSIG, SIGKILL);
  // The parent may have died between fork and prctl: then nobody would ever stop us.
  if (getppid() != parent) _exit(127);
  sigset_t none;
  sigemptyset(&none);
  sigprocmask(SIG_SETMASK, &none, nullptr);
  struct sigaction default_action {};
  default_action.sa_handler = SIG_DFL;
  for (int sig = 1; sig < NSIG; ++sig) sigaction(sig, &default_action, nullptr);
  const int null_fd = open("/dev/null", O_RDONLY);
  if (null_fd >= 0) dup2(null_fd, 0);
  dup2(out_fd, 1);
  dup2(err_fd, 2);
  // Drop every other descriptor (LCM sockets, other children's pipes, log files).
  if (syscall(SYS_close_range, 3U, ~0U, 0U) != 0) {
    for (int fd = 3; fd < 4096; ++fd) close(fd);
  }
  execve(path, argv, envp);
  const char message[] = "jolt-procman: execve failed\n";
  [[maybe_unused]] ssize_t ignored = write(2, message, sizeof(message) - 1);
  _exit(127);
}

}  // namespace

std::string findExecutable(const std::string& command) {
  if (command.find('/') != std::string::npos) {
    return isExecutableFile(command) ? command : "";
  }
  const char* path_env = std::getenv("PATH");
  std::stringstream dirs(path_env ? path_env : "/usr/bin:/bin");
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    const std::string candidate = (dir.empty() ? "." : dir) + "/" + command;
    if (isExecutableFile(candidate)) return candidate;
  }
  return "";
}

SpawnedChild spawnChild(const std::string& path, const std::string& argv0,
                        const std::vector<std::string>& args,
                        const std::map<std::string, std::string>& env) {
  // Build argv and envp before fork: allocation is not allowed in the child.
  std::vector<std::string> argv_storage;
  argv_storage.push_back(argv0);
  argv_storage.insert(argv_storage.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& arg : argv_storage) argv.push_back(arg.data());
  argv.push_back(nullptr);

  std::map<std::string, std::string> merged;
  for (char** entry = environ; entry && *entry; ++entry) {
    const char* eq = std::strchr(*entry, '=');
    if (eq) merged[std::string(*entry, static_cast<size_t>(eq - *entry))] = eq + 1;
  }
  for (const auto& [key, value] : env) merged[key] = value;
  std::vector<std::string> env_storage;
  for (const auto& [key, value] : merged) env_storage.push_back(key + "=" + value);
  std::vector<char*> envp;
  for (std::string& entry : env_storage) envp.push_back(entry.data());
  envp.push_back(nullptr);

  int out_pipe[2];
  int err_pipe[2];
  if (pipe2(out_pipe, O_CLOEXEC) != 0) {
    throw std::runtime_error("procman: pipe for '" + path + "': " + std::strerror(errno));
  }
  if (pipe2(err_pipe, O_CLOEXEC) != 0) {
    close(out_pipe[0]);
    close(out_pipe[1]);
    throw std::runtime_error("procman: pipe for '" + path + "': " + std::strerror(errno));
  }
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid < 0) {
    for (int fd : {out_pipe[0], out_pipe[1], err_pipe[0], err_pipe[1]}) close(fd);
    throw std::runtime_error("procman: fork for '" + path + "': " + std::strerror(errno));
  }
  if (pid == 0) execChild(parent, out_pipe[1], err_pipe[1], path.c_str(), argv.data(), envp.data());
  // Also set the group here, so the parent can signal it even before the child ran.
  setpgid(pid, pid);
  close(out_pipe[1]);
  close(err_pipe[1]);
  fcntl(out_pipe[0], F_SETFL, fcntl(out_pipe[0], F_GETFL) | O_NONBLOCK);
  fcntl(err_pipe[0], F_SETFL, fcntl(err_pipe[0], F_GETFL) | O_NONBLOCK);
  return SpawnedChild{pid, out_pipe[0], err_pipe[0]};
}

ResourceSample sampleResources(pid_t pid) {
  ResourceSample sample;
  std::ifstream stat_file("/proc/" + std::to_string(pid) + "/stat");
  std::string stat_line;
  if (!std::getline(stat_file, stat_line)) return sample;
  // The command name may contain spaces and parentheses: fields start after the last ')'.
  const size_t close_paren = stat_line.rfind(')');
  if (close_paren == std::string::npos) return sample;
  std::istringstream fields(stat_line.substr(close_paren + 2));
  std::string field;
  // Fields after the name, 1-based from "state" (field 3 of the man page): utime is 14, stime 15.
  double utime_ticks = 0;
  double stime_ticks = 0;
  for (int index = 3; index <= 15 && fields >> field; ++index) {
    if (index == 14) utime_ticks = std::atof(field.c_str());
    if (index == 15) stime_ticks = std::atof(field.c_str());
  }
  const double ticks_per_second = static_cast<double>(sysconf(_SC_CLK_TCK));
  sample.cpu_seconds = (utime_ticks + stime_ticks) / ticks_per_second;
  std::ifstream statm_file("/proc/" + std::to_string(pid) + "/statm");
  long size_pages = 0;
  long resident_pages = 0;
  if (statm_file >> size_pages >> resident_pages) {
    sample.rss_mb = static_cast<double>(resident_pages) *
                    static_cast<double>(sysconf(_SC_PAGESIZE)) / (1024.0 * 1024.0);
  }
  sample.valid = true;
  return sample;
}

int exitCodeFromStatus(int status) {
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return -WTERMSIG(status);
  return 0;
}

}  // namespace jolt::procman
