jolt_add_test(NAME test_lcmio SOURCES test_lcmio.cc test_state_stream.cc LIBS jolt::lcmio LABELS unit
              TIMEOUT 60)
# The same round trip over real UDP multicast, inside a private network namespace.
jolt_add_test(NAME test_lcm_multicast SOURCES test_lcm_multicast.cc LIBS jolt::lcmio
              LABELS integration TIMEOUT 60 NETNS)
# Malformed payloads (issue 22): regression tests of the hardened decode path, on memq.
jolt_add_test(NAME test_lcmio_decode SOURCES test_lcmio_decode.cc LIBS jolt::lcmio LABELS unit
              TIMEOUT 60)
# Authenticated commands (issue 22, docs/security.md), on memq.
jolt_add_test(NAME test_lcmio_auth SOURCES test_lcmio_auth.cc LIBS jolt::lcmio LABELS unit
              TIMEOUT 60)
