// The part of real-time setup a jolt process does itself (issue 22, defect 8).
//
// jolt-procman gives a process the scheduling policy, priority and CPU affinity of its
// `realtime:` group-config entry before exec, so every thread it creates inherits them
// (docs/procman.md "Real time"). Memory locks do not survive exec (mlockall(2)), so procman asks
// for them through the environment and the process locks its own memory first thing in main:
// after that no page fault (a disk or zeroing wait of tens of microseconds to milliseconds) can
// land in the control loop.
#pragma once

#include <string>

namespace jolt::lcmio {

// "1": lock all current and future memory (set by jolt-procman in real-time runs).
inline constexpr const char* kLockMemoryEnv = "JOLT_LOCK_MEMORY";

// If $JOLT_LOCK_MEMORY is "1": mlockall(MCL_CURRENT | MCL_FUTURE). Then, or when the process
// already runs under a real-time policy, prints one line to stderr,
//   "<program>: real-time: SCHED_FIFO priority 80, CPUs 0-1, memory locked"
// or, when locking is not permitted, why ("cannot lock memory (mlockall: ...; RLIMIT_MEMLOCK =
// 8 MiB, needs CAP_IPC_LOCK or a higher `ulimit -l`)"), or that mlockall succeeded but VmLck
// (/proc/self/status) stayed 0 kB (AddressSanitizer builds). The process goes on either way. Prints
// nothing for an ordinary process that asked for nothing.
void setUpRealtimeFromEnvironment(const std::string& program);

// The calling thread's scheduling: "SCHED_FIFO priority 80, CPUs 0-1" / "SCHED_OTHER, CPUs 0-1".
std::string describeScheduling();

}  // namespace jolt::lcmio
