// Starting a child in its own process group, with its output on pipes, so the manager can
// signal the whole group and capture every line.
#pragma once

#include <sys/types.h>

#include <map>
#include <string>
#include <vector>

namespace jolt::procman {

struct SpawnedChild {
  pid_t pid = 0;       // also the process group id
  int stdout_fd = -1;  // read ends, non-blocking, close-on-exec
  int stderr_fd = -1;
};

// Resolves `command` to an executable path: as given if it contains '/', else through PATH.
// Returns "" if there is no such executable.
std::string findExecutable(const std::string& command);

// Forks and execs `path` with `args` (argv[1..]) and the current environment plus `env`.
// The child gets its own process group, stdin from /dev/null, SIGKILL when this thread dies
// (PR_SET_PDEATHSIG), default signal dispositions and no inherited descriptors but 0-2.
// Throws std::runtime_error (naming the command) if pipes or fork fail.
SpawnedChild spawnChild(const std::string& path, const std::string& argv0,
                        const std::vector<std::string>& args,
                        const std::map<std::string, std::string>& env);

// Resource use of a running process, read from /proc.
struct ResourceSample {
  bool valid = false;
  double cpu_seconds = 0.0;  // user + system time
  double rss_mb = 0.0;       // resident set size [MiB]
};
ResourceSample sampleResources(pid_t pid);

// Decodes a waitpid status: the exit code, or -signal when killed by a signal.
int exitCodeFromStatus(int status);

}  // namespace jolt::procman
