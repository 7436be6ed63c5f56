#include "jolt/lcmio/realtime.h"

#include <sched.h>
#include <sys/mman.h>
#include <sys/resource.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace jolt::lcmio {
namespace {

constexpr double kBytesPerMiB = 1024.0 * 1024.0;

std::string policyName(int policy) {
  switch (policy) {
    case SCHED_FIFO:
      return "SCHED_FIFO";
    case SCHED_RR:
      return "SCHED_RR";
    case SCHED_OTHER:
      return "SCHED_OTHER";
    case SCHED_BATCH:
      return "SCHED_BATCH";
    case SCHED_IDLE:
      return "SCHED_IDLE";
    default:
      return "policy " + std::to_string(policy);
  }
}

// "0-1,3" for the CPU set.
std::string cpuList(const cpu_set_t& cpus) {
  std::string text;
  for (int cpu = 0; cpu < CPU_SETSIZE; ++cpu) {
    if (!CPU_ISSET(cpu, &cpus)) continue;
    int last = cpu;
    while (last + 1 < CPU_SETSIZE && CPU_ISSET(last + 1, &cpus)) ++last;
    text += (text.empty() ? "" : ",") + std::to_string(cpu) +
            (last > cpu ? "-" + std::to_string(last) : "");
    cpu = last;
  }
  return text;
}

std::string memlockLimit() {
  rlimit limit{};
  if (getrlimit(RLIMIT_MEMLOCK, &limit) != 0) return "unknown";
  if (limit.rlim_cur == RLIM_INFINITY) return "unlimited";
  char text[32];
  std::snprintf(text, sizeof(text), "%.0f MiB", static_cast<double>(limit.rlim_cur) / kBytesPerMiB);
  return text;
}

// VmLck of /proc/self/status [kB]; -1 when unreadable.
long lockedKibOfSelf() {
  std::FILE* status = std::fopen("/proc/self/status", "r");
  if (status == nullptr) return -1;
  char line[256];
  long kib = -1;
  while (std::fgets(line, sizeof(line), status) != nullptr) {
    if (std::sscanf(line, "VmLck: %ld kB", &kib) == 1) break;
  }
  std::fclose(status);
  return kib;
}

}  // namespace

std::string describeScheduling() {
  const int policy = sched_getscheduler(0);
  std::string text = policyName(policy);
  if (policy == SCHED_FIFO || policy == SCHED_RR) {
    sched_param param{};
    sched_getparam(0, &param);
    text += " priority " + std::to_string(param.sched_priority);
  }
  cpu_set_t cpus;
  CPU_ZERO(&cpus);
  if (sched_getaffinity(0, sizeof(cpus), &cpus) == 0) text += ", CPUs " + cpuList(cpus);
  return text;
}

void setUpRealtimeFromEnvironment(const std::string& program) {
  const char* lock = std::getenv(kLockMemoryEnv);
  const bool lock_asked = lock != nullptr && std::string(lock) == "1";
  const int policy = sched_getscheduler(0);
  if (!lock_asked && policy != SCHED_FIFO && policy != SCHED_RR) return;
  std::string memory = "memory not locked";
  if (lock_asked) {
    if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
      // Checked, not assumed: AddressSanitizer's mlockall interceptor returns success and
      // locks nothing (found running the procman tests under ASan, issue 22 defect 7).
      memory = lockedKibOfSelf() == 0
                   ? "mlockall reported success but nothing is locked (VmLck 0 kB; an "
                     "AddressSanitizer build does not lock memory): page faults may delay the loop"
                   : "memory locked";
    } else {
      memory = std::string("cannot lock memory (mlockall: ") + std::strerror(errno) +
               "; RLIMIT_MEMLOCK = " + memlockLimit() +
               ", needs CAP_IPC_LOCK or a higher `ulimit -l`): page faults may delay the loop";
    }
  }
  std::fprintf(stderr, "%s: real-time: %s, %s\n", program.c_str(), describeScheduling().c_str(),
               memory.c_str());
}

}  // namespace jolt::lcmio
