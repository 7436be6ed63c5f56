# LCM helpers for processes: typed publish/subscribe with timeouts, heartbeats, channel names
# and the URL from config. Libraries outside procs/ never link this.
# The hardened decode path alone (decode.h: validator over the generated wire layout), without
# LCM transport or config, so the fuzz targets (tests/fuzz) link nothing else.
add_library(jolt_lcmio_decode src/decode.cc)
add_library(jolt::lcmio_decode ALIAS jolt_lcmio_decode)
target_include_directories(jolt_lcmio_decode PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(jolt_lcmio_decode PUBLIC jolt::lcmtypes)

# Authenticated commands: libsodium's crypto_auth (HMAC-SHA-512-256), Debian libsodium-dev.
pkg_check_modules(SODIUM REQUIRED IMPORTED_TARGET libsodium)

add_library(jolt_lcmio src/auth.cc src/bus.cc src/heartbeat.cc src/channels.cc src/process_args.cc
            src/realtime.cc src/state_stream.cc)
add_library(jolt::lcmio ALIAS jolt_lcmio)
target_include_directories(jolt_lcmio PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(jolt_lcmio PUBLIC jolt::lcmio_decode jolt::lcmtypes jolt::config jolt::cli
                                 PRIVATE PkgConfig::SODIUM)
