#include "jolt/logtool/controller_process.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <thread>
#include <vector>

extern char** environ;

namespace jolt::logtool {
namespace {

constexpr auto kReapPoll = std::chrono::milliseconds(10);

int statusOf(int wait_status) {
  if (WIFEXITED(wait_status)) return WEXITSTATUS(wait_status);
  if (WIFSIGNALED(wait_status)) return -WTERMSIG(wait_status);
  return -1;
}

}  // namespace

std::string defaultControllerBinary() {
  std::error_code error;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", error);
  return (error ? std::filesystem::path("jolt-controller") : self.parent_path() / "jolt-controller")
      .string();
}

ControllerProcess::ControllerProcess(const Options& options) : options_(options) {
  if (access(options_.binary.c_str(), X_OK) != 0) {
    throw std::runtime_error("cannot start the controller: '" + options_.binary +
                             "' is not executable (" + std::strerror(errno) + ")");
  }
  const int output =
      open(options_.output_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (output < 0) {
    throw std::runtime_error("cannot start the controller: cannot create '" + options_.output_file +
                             "' (" + std::strerror(errno) + ")");
  }
  // Everything the child needs, built before fork (only async-signal-safe calls after it).
  std::vector<std::string> args = {options_.binary, "--config", options_.config, "--lockstep"};
  std::vector<char*> argv;
  for (std::string& arg : args) argv.push_back(arg.data());
  argv.push_back(nullptr);
  std::vector<std::string> env_strings;
  for (char** e = environ; *e; ++e) {
    if (std::strncmp(*e, "LCM_DEFAULT_URL=", std::strlen("LCM_DEFAULT_URL=")) != 0) {
      env_strings.emplace_back(*e);
    }
  }
  env_strings.push_back("LCM_DEFAULT_URL=" + options_.lcm_url);
  std::vector<char*> envp;
  for (std::string& entry : env_strings) envp.push_back(entry.data());
  envp.push_back(nullptr);
  pid_ = fork();
  if (pid_ < 0) {
    close(output);
    throw std::runtime_error(std::string("cannot start the controller: fork: ") +
                             std::strerror(errno));
  }
  if (pid_ == 0) {
    dup2(output, STDOUT_FILENO);
    dup2(output, STDERR_FILENO);
    execve(argv[0], argv.data(), envp.data());
    _exit(127);
  }
  close(output);
}

ControllerProcess::~ControllerProcess() { stop(); }

bool ControllerProcess::running() {
  if (exited_ || pid_ <= 0) return false;
  int status = 0;
  if (waitpid(pid_, &status, WNOHANG) == pid_) {
    exited_ = true;
    exit_status_ = statusOf(status);
  }
  return !exited_;
}

std::string ControllerProcess::lastOutputLine() const {
  std::ifstream in(options_.output_file);
  std::string line, last;
  while (std::getline(in, line)) {
    if (!line.empty()) last = line;
  }
  return last;
}

std::string ControllerProcess::exitSummary() const {
  return "exited with status " + std::to_string(exit_status_) + ": " + lastOutputLine() +
         " (output: " + options_.output_file + ")";
}

int ControllerProcess::stop() {
  if (!running()) return exit_status_;
  kill(pid_, SIGTERM);
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::milliseconds(kStopTimeoutMs);
  while (running() && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(kReapPoll);
  }
  if (running()) {
    kill(pid_, SIGKILL);
    int status = 0;
    waitpid(pid_, &status, 0);
    exited_ = true;
    exit_status_ = statusOf(status);
  }
  return exit_status_;
}

}  // namespace jolt::logtool
